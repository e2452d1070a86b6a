//! The front door holds: every relative link of every Markdown file resolves (the file, and the
//! heading where the link names one), the README's example spec plans, the specs users run
//! say in at most ten lines what runs, and today's code gives the committed lockfiles their
//! keys (`mmots verify --keys`, which computes nothing).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every Markdown file of the checkout, outside build and run outputs.
fn markdown(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.is_dir() {
            if !name.starts_with('.') && !["target", "out", "node_modules"].contains(&name.as_str()) {
                markdown(&p, out);
            }
        } else if name.ends_with(".md") {
            out.push(p);
        }
    }
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The lines of a Markdown text outside its fenced code blocks.
fn prose(text: &str) -> impl Iterator<Item = &str> {
    let mut fence = false;
    text.lines().filter(move |line| {
        if line.trim_start().starts_with("```") {
            fence = !fence;
            return false;
        }
        !fence
    })
}

/// The anchors of a Markdown file's headings (outside code blocks), with GitHub's `-1`, `-2`
/// for repeats.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    for line in prose(text) {
        if let Some(h) = line.strip_prefix('#') {
            let h = h.trim_start_matches('#');
            if h.starts_with(' ') {
                let base = slug(&h.replace('`', ""));
                let mut a = base.clone();
                let mut n = 1;
                while seen.contains(&a) {
                    a = format!("{base}-{n}");
                    n += 1;
                }
                seen.insert(a);
            }
        }
    }
    seen
}

/// The targets of the inline links and images of a Markdown text, outside code.
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in prose(text) {
        // Drop inline code spans, where `](` is no link.
        let mut plain = String::new();
        for (k, part) in line.split('`').enumerate() {
            if k % 2 == 0 {
                plain.push_str(part);
            }
        }
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(j) = after.find(')') else { break };
            out.push(after[..j].split_whitespace().next().unwrap_or("").to_string());
            rest = &after[j..];
        }
    }
    out
}

#[test]
fn every_relative_markdown_link_resolves() {
    let mut files = Vec::new();
    markdown(&root(), &mut files);
    assert!(files.len() > 10, "found only {} Markdown files", files.len());
    let mut broken = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for l in links(&text) {
            if l.is_empty() || l.contains("://") || l.starts_with("mailto:") {
                continue;
            }
            let (path, anchor) = match l.split_once('#') {
                Some((p, a)) => (p, Some(a)),
                None => (l.as_str(), None),
            };
            let target = if path.is_empty() { f.clone() } else { f.parent().unwrap().join(path) };
            let rel = f.strip_prefix(root()).unwrap().display().to_string();
            if !target.exists() {
                broken.push(format!("{rel}: {l}: no such file"));
                continue;
            }
            if let (Some(a), true) = (anchor, target.extension().is_some_and(|e| e == "md")) {
                let there = anchors(&std::fs::read_to_string(&target).unwrap());
                if !there.contains(a) {
                    broken.push(format!("{rel}: {l}: no heading with that anchor"));
                }
            }
        }
    }
    assert!(broken.is_empty(), "{} broken link(s):\n{}", broken.len(), broken.join("\n"));
}

#[test]
fn the_link_checker_sees_a_broken_link_and_an_anchor() {
    let text = "# Top `x`\n## A b, c\n## A b, c\n[ok](#a-b-c-1) `[no](code)`\n```\n[no](fence)\n```\n";
    assert_eq!(links(text), vec!["#a-b-c-1"]);
    let a = anchors(text);
    assert!(a.contains("top-x") && a.contains("a-b-c") && a.contains("a-b-c-1"), "{a:?}");
}

fn mmots(args: &[&str], store: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mmots"))
        .current_dir(root())
        .env("MMOTS_STORE", store)
        .args(args)
        .output()
        .expect("run mmots")
}

#[test]
fn the_readme_spec_plans() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = readme.find("```yaml\n").expect("README has a yaml example") + 8;
    let end = start + readme[start..].find("```").unwrap();
    let spec = &readme[start..end];
    assert!(spec.lines().count() <= 25, "the README's spec has {} lines", spec.lines().count());
    let dir = std::env::temp_dir().join(format!("mmots-readme-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("my-bc.yaml");
    std::fs::write(&file, spec).unwrap();
    let o = mmots(&["status", file.to_str().unwrap()], &dir.join("store"));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}{}", out, String::from_utf8_lossy(&o.stderr));
    // 1 scenario, 1 rollout, 1 training, 4 evaluations, 1 report.
    assert!(out.contains("8 instance(s): 0 cached, 8 would run"), "{out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_specs_users_run_say_in_ten_lines_what_runs() {
    let mut specs: Vec<PathBuf> = Vec::new();
    for d in ["experiments", "experiments/paper"] {
        for e in std::fs::read_dir(root().join(d)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "yaml") {
                specs.push(p);
            }
        }
    }
    assert!(specs.len() >= 8);
    for p in specs {
        let text = std::fs::read_to_string(&p).unwrap();
        let header = text.lines().take_while(|l| l.starts_with('#')).count();
        assert!((1..=10).contains(&header), "{}: a header of {header} lines", p.display());
    }
}

/// Lockfiles that record the code of an earlier day: key format 1, or runs made before the
/// oneDNN kernels were pinned (2026-12-20), or an earlier maisac version. Their studies'
/// READMEs say which commit reproduces them. Every other committed lockfile must keep its
/// keys under today's code.
const OF_AN_EARLIER_DAY: &[&str] = &[
    "experiments/studies/cql/cql-budget.lock",
    "experiments/studies/cql/cql-lagrange.lock",
    "experiments/studies/cql/cql-target.lock",
    "experiments/studies/offline-budget/data-size.lock",
    "experiments/studies/offline-budget/maidt-steps.lock",
    "experiments/studies/training-levers/late.lock",
    "experiments/studies/training-levers/long-training-fresh.lock",
    "experiments/studies/training-levers/long-training-validation.lock",
    "experiments/studies/training-levers/long-training.lock",
    "experiments/studies/training-levers/margin.lock",
    "experiments/studies/training-levers/safety.lock",
    "experiments/studies/training-levers/selection-size.lock",
    "experiments/studies/training-levers/shield-30.lock",
    "experiments/studies/training-levers/shield-weight.lock",
    "experiments/studies/training-levers/shield.lock",
    "experiments/studies/training-levers/spawn-near.lock",
    "experiments/studies/training-levers/stage2-pursuers.lock",
];

fn lockfiles(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            lockfiles(&p, out);
        } else if p.extension().is_some_and(|x| x == "lock") {
            out.push(p);
        }
    }
}

#[test]
fn todays_code_gives_the_committed_lockfiles_their_keys() {
    let mut locks = Vec::new();
    lockfiles(&root().join("experiments"), &mut locks);
    locks.sort();
    let store = std::env::temp_dir().join(format!("mmots-keys-{}", std::process::id()));
    let mut checked = 0;
    let mut bad = Vec::new();
    for lock in locks {
        let rel = lock.strip_prefix(root()).unwrap().display().to_string();
        let name = lock.file_name().unwrap().to_string_lossy().to_string();
        // `<spec>.lock`; a profile's `<spec>.<profile>.lock` is checked with `--profile`.
        let mut parts = name.trim_end_matches(".lock").splitn(2, '.');
        let stem = parts.next().unwrap().to_string();
        let profile = parts.next();
        let spec = lock.with_file_name(format!("{stem}.yaml"));
        let mut args = vec!["verify".to_string(), spec.display().to_string(), "--keys".into()];
        if let Some(p) = profile {
            args.extend(["--profile".into(), p.to_string()]);
        }
        let o = mmots(&args.iter().map(String::as_str).collect::<Vec<_>>(), &store);
        let out = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
        if OF_AN_EARLIER_DAY.contains(&rel.as_str()) {
            // Still of an earlier day: when one verifies again, take it off the list.
            assert!(!o.status.success(), "{rel} keeps its keys now: take it off OF_AN_EARLIER_DAY\n{out}");
            continue;
        }
        checked += 1;
        if !o.status.success() || out.contains("KEY CHANGED") {
            bad.push(format!("{rel}:\n{out}"));
        }
    }
    let _ = std::fs::remove_dir_all(&store);
    assert!(checked >= 30, "checked {checked} lockfiles");
    assert!(bad.is_empty(), "keys moved:\n{}", bad.join("\n"));
}

/// The modules of a crate's `src` and, for each, the modules it names by a `crate::` path
/// outside comments and its tests.
fn module_graph(src: &Path) -> std::collections::BTreeMap<String, BTreeSet<String>> {
    fn files(d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut all = Vec::new();
    files(src, &mut all);
    let name = |p: &Path| {
        let rel = p.strip_prefix(src).unwrap().with_extension("");
        let s = rel.to_string_lossy().replace("/mod", "").replace('/', "::");
        if s == "lib" || s == "main" {
            "crate".to_string()
        } else {
            s
        }
    };
    let mods: BTreeSet<String> = all.iter().map(|p| name(p)).collect();
    let mut g = std::collections::BTreeMap::new();
    for p in &all {
        let m = name(p);
        let text = std::fs::read_to_string(p).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        let mut uses = BTreeSet::new();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for (i, _) in line.match_indices("crate::") {
                let path: String =
                    line[i + 7..].chars().take_while(|c| c.is_ascii_lowercase() || *c == '_' || *c == ':').collect();
                let parts: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
                let two = parts.iter().take(2).copied().collect::<Vec<_>>().join("::");
                for cand in [two, parts.first().map(|s| s.to_string()).unwrap_or_default()] {
                    let related =
                        cand == m || m.starts_with(&format!("{cand}::")) || cand.starts_with(&format!("{m}::"));
                    if mods.contains(&cand) && !related {
                        uses.insert(cand);
                        break;
                    }
                }
            }
        }
        g.insert(m, uses);
    }
    g
}

/// Every path from a module of `src` back to itself.
fn circles(src: &Path) -> Vec<String> {
    let g = module_graph(src);
    let mut out = Vec::new();
    for start in g.keys() {
        let mut stack = vec![(start.clone(), vec![start.clone()])];
        while let Some((at, path)) = stack.pop() {
            for next in &g[&at] {
                if next == start {
                    out.push(format!("{}: {}", src.display(), path.join(" -> ")));
                } else if !path.contains(next) && path.len() < 8 {
                    let mut p = path.clone();
                    p.push(next.clone());
                    stack.push((next.clone(), p));
                }
            }
        }
    }
    out
}

#[test]
fn no_module_imports_one_that_imports_it() {
    let crates = ["src", "pipeline/src", "remote/src"].into_iter().map(|s| root().join(s)).chain(
        std::fs::read_dir(root().join("stages")).unwrap().map(|e| e.unwrap().path().join("src")).filter(|p| p.is_dir()),
    );
    let found: Vec<String> = crates.flat_map(|src| circles(&src)).collect();
    assert!(found.is_empty(), "import circles:\n{}", found.join("\n"));
    // The check sees one: a.rs and b.rs that name each other (a comment and a test do not count).
    let dir = std::env::temp_dir().join(format!("mmots-circle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("lib.rs"), "pub mod a;\npub mod b;\n").unwrap();
    std::fs::write(dir.join("a.rs"), "use crate::b::B;\npub struct A;\n").unwrap();
    std::fs::write(dir.join("b.rs"), "// crate::a::A\npub struct B;\n#[cfg(test)]\nuse crate::a::A;\n").unwrap();
    assert!(circles(&dir).is_empty());
    std::fs::write(dir.join("b.rs"), "pub struct B(crate::a::A);\n").unwrap();
    assert_eq!(circles(&dir).len(), 2, "{:?}", circles(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}
