//! Our results beside the paper's (the trends and Fig 13 numbers in MODEL-NOTES): each claim
//! the inputs can test is stated with our numbers and a plain verdict.

use std::fmt::Write;

use crate::facts::Facts;

fn trend(ys: &[f64]) -> &'static str {
    let (first, last) = (ys[0], ys[ys.len() - 1]);
    // More than one change of direction is no trend the paper names (noise, at our scale).
    let steps: Vec<f64> = ys.windows(2).map(|w| w[1] - w[0]).filter(|d| *d != 0.0).collect();
    if steps.windows(2).filter(|d| (d[0] > 0.0) != (d[1] > 0.0)).count() > 1 {
        return "goes up and down";
    }
    let (imax, _) = ys.iter().enumerate().fold((0, f64::NEG_INFINITY), |b, (i, &y)| if y > b.1 { (i, y) } else { b });
    let (imin, _) = ys.iter().enumerate().fold((0, f64::INFINITY), |b, (i, &y)| if y < b.1 { (i, y) } else { b });
    let inner = |i: usize| i > 0 && i + 1 < ys.len();
    if inner(imax) && ys[imax] > first.max(last) {
        "rises then falls"
    } else if inner(imin) && ys[imin] < first.min(last) {
        "falls then rises"
    } else if last > first {
        "rises"
    } else if last < first {
        "falls"
    } else {
        "is flat"
    }
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "**agrees**"
    } else {
        "**does not agree**"
    }
}

/// The comparison, as Markdown bullets (empty when nothing can be compared).
pub(crate) fn compare(f: &Facts) -> String {
    let mut md = String::new();
    // Fig 3: MAISAC against IPPO.
    let find = |p: &str| f.learning.iter().find(|l| l.0.split('[').next() == Some(p));
    if let (Some(sac), Some(ppo)) = (find("maisac").or_else(|| find("train")), find("ippo")) {
        let _ = writeln!(
            md,
            "- Fig 3, paper: MAISAC rises faster than IPPO and ends higher. Ours: mean reward per pursuer over \
             training {:.0} (MAISAC) against {:.0} (IPPO), last quarter {:.0} against {:.0}: {}.",
            sac.3,
            ppo.3,
            sac.2,
            ppo.2,
            verdict(sac.3 > ppo.3 && sac.2 > ppo.2)
        );
    }
    for (label, first, last, _) in &f.learning {
        if label.starts_with("ippo") {
            continue;
        }
        let _ = writeln!(
            md,
            "- Learning, paper: the reward rises over training. Ours ({label}): first window {first:.0}, last quarter {last:.0}: {}.",
            verdict(last > first)
        );
    }
    // Figs 4-6: trends along each swept axis.
    for (axis, pts) in &f.sweeps {
        let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let ours = trend(&ys);
        let expected: &[&str] = if axis.contains("v_max") {
            &["rises", "rises then falls"]
        } else if axis.contains("w_collision") || axis.contains("safe_distance") {
            &["rises then falls"]
        } else if axis.contains("w_approach") || axis.contains("w_capture") {
            &["rises"]
        } else {
            &[]
        };
        if expected.is_empty() {
            let _ = writeln!(md, "- `{axis}`: the reward {ours} over {:?} (the paper sweeps no such axis).", pts);
            continue;
        }
        let paper = if axis.contains("v_max") { "rises with V_max, then levels off" } else { expected[0] };
        let vals = pts.iter().map(|(x, y)| format!("{x}: {y:.0}")).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            md,
            "- `{axis}`, paper: the reward {paper}. Ours: it {ours} ({vals}): {}.",
            verdict(expected.contains(&ours))
        );
    }
    // Fig 8: MAIDT losses.
    let dt: Vec<_> = f.losses.iter().filter(|l| l.0.contains("maidt")).collect();
    if !dt.is_empty() {
        let first = dt.iter().map(|l| l.2).sum::<f64>() / dt.len() as f64;
        let last = dt.iter().map(|l| l.3).sum::<f64>() / dt.len() as f64;
        let _ = writeln!(
            md,
            "- Fig 8, paper: the MAIDT losses fall from about 0.79-0.82 to about 0.075-0.078 (a tenth). Ours: from \
             {first:.3} to {last:.3} on average over {} vehicles ({:.1}x lower): {} on the fall{}.",
            dt.len(),
            first / last,
            verdict(last < first),
            if first / last >= 5.0 { "" } else { ", which is smaller than the paper's" }
        );
    }
    // Fig 13: MAIDT, BC and CQL with 1 to 4 pursuers.
    let paper: [(&str, f64, f64); 3] =
        [("cql", 17268.0, 30798.0), ("maidt", 17411.0, 31586.0), ("bc", 13947.0, 24890.0)];
    let mut scenarios: Vec<&str> = f.evals.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.sort_unstable();
    scenarios.dedup();
    for sc in scenarios {
        // A learner's row: trained on the expert data when the labels say which.
        let get = |pol: &str, n: u32| {
            let rows =
                || f.evals.iter().filter(|r| r.scenario == sc && r.pursuers == n && !r.policy.contains("filter"));
            rows().find(|r| r.policy == format!("{pol} (expert data)")).or_else(|| rows().find(|r| r.policy == pol))
        };
        let labelled =
            |label: &str, n: u32| f.evals.iter().find(|r| r.scenario == sc && r.pursuers == n && r.policy == label);
        let pairs: Vec<(u32, f64, f64)> = (1..=4)
            .filter_map(|n| {
                Some((n, labelled("maidt (expert data)", n)?.mean, labelled("maidt (suboptimal data)", n)?.mean))
            })
            .collect();
        if !pairs.is_empty() {
            let better = pairs.iter().filter(|p| p.1 > p.2).count();
            let _ = writeln!(
                md,
                "- Data quality ({sc}), paper (Figs 9-12): MAIDT trained on the expert data does better than on the \
                 suboptimal data. Ours: better with {better} of {} numbers of pursuers ({}): {}.",
                pairs.len(),
                pairs.iter().map(|p| format!("{}: {:.0} vs {:.0}", p.0, p.1, p.2)).collect::<Vec<_>>().join(", "),
                verdict(better == pairs.len())
            );
        }
        if let (Some(a), Some(b)) = (labelled("maidt (expert data) + filter", 4), get("maidt", 4)) {
            let _ = writeln!(
                md,
                "- Safety filter ({sc}, not in the paper): MAIDT with 4 pursuers {:.0} with the filter against {:.0} \
                 without, collisions per episode {:.2} against {:.2}.",
                a.mean, b.mean, a.collisions, b.collisions
            );
        }
        let counts: Vec<u32> = (1..=4).filter(|&n| get("maidt", n).is_some() && get("bc", n).is_some()).collect();
        if !counts.is_empty() {
            let above = counts.iter().filter(|&&n| get("maidt", n).unwrap().mean > get("bc", n).unwrap().mean).count();
            let _ = writeln!(
                md,
                "- Fig 13 ({sc}), paper: MAIDT above BC with every number of pursuers. Ours: above with {above} of {} \
                 ({}): {}.",
                counts.len(),
                counts
                    .iter()
                    .map(|&n| format!("{n}: {:.0} vs {:.0}", get("maidt", n).unwrap().mean, get("bc", n).unwrap().mean))
                    .collect::<Vec<_>>()
                    .join(", "),
                verdict(above == counts.len())
            );
        }
        for (pol, one, four) in paper {
            if let (Some(a), Some(b)) = (get(pol, 1), get(pol, 4)) {
                let _ = writeln!(
                    md,
                    "- Fig 13 ({sc}), paper: {pol} rises from {one:.0} with 1 pursuer to {four:.0} with 4. Ours: {:.0} to \
                     {:.0}: {} on the rise; our rewards are on another scale (see docs/model.md), so the numbers differ.",
                    a.mean,
                    b.mean,
                    verdict(b.mean > a.mean)
                );
            }
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trends_are_named() {
        assert_eq!(trend(&[1.0, 2.0, 3.0]), "rises");
        assert_eq!(trend(&[1.0, 3.0, 2.0]), "rises then falls");
        assert_eq!(trend(&[3.0, 1.0, 2.0]), "falls then rises");
        assert_eq!(trend(&[3.0, 2.0, 1.0]), "falls");
        assert_eq!(trend(&[1.0, 3.0, 3.0, 2.0]), "rises then falls");
        assert_eq!(trend(&[-17.0, -5.6, -16.0, -6.7, -11.6]), "goes up and down");
    }
}
