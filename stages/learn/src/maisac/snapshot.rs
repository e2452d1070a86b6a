//! MAISAC's checkpoints between two rounds of games: what a snapshot writes and how a
//! training goes on from one.

use super::*;

/// A training between two rounds of games: what a checkpoint holds.
pub struct TrainSnapshot<'a> {
    pub(super) agents: &'a Learners,
    pub(super) buffers: &'a [Replay],
    pub(super) rng: &'a ChaCha8Rng,
    pub(super) steps: usize,
    pub(super) credit: f64,
    /// Draws of the act pass on the games' thread (see [`crate::on_stream`]).
    pub(super) act_draws: u64,
    pub(super) round: u32,
    pub(super) episodes: u32,
    pub(super) history: &'a [EpisodeRecord],
}

const STATE_MAGIC: &[u8; 8] = b"mmotsck1";

fn intern_end(s: &str) -> &'static str {
    const KNOWN: &[&str] =
        &["running", "absent", "collision", "boundary", "vortex", "captured", "step-limit", "no-opponent"];
    KNOWN.iter().copied().find(|k| *k == s).unwrap_or_else(|| Box::leak(s.to_string().into_boxed_str()))
}

impl TrainSnapshot<'_> {
    /// Episodes finished.
    pub fn episodes_done(&self) -> u32 {
        self.episodes
    }

    /// Write the whole state into `dir` (which must exist and be empty).
    pub fn write(&self, dir: &Path) -> Result<(), String> {
        use crate::checkpoint::{put_rng, write, Writer};
        for (k, (ens, _)) in self.agents.groups.iter().enumerate() {
            ens.save_state(dir, &format!("group{k}"))?;
        }
        let mut w = Writer::default();
        w.0.extend_from_slice(STATE_MAGIC);
        w.u64(crate::checkpoint::FORMAT as u64);
        w.u64(self.round as u64);
        w.u64(self.steps as u64);
        w.u64(self.credit.to_bits());
        w.u64(crate::draws_so_far().unwrap_or(0));
        w.u64(self.act_draws);
        put_rng(&mut w, self.rng);
        w.u64(self.buffers.len() as u64);
        for b in self.buffers {
            b.put_state(&mut w);
        }
        w.u64(self.history.len() as u64);
        for r in self.history {
            w.u64(r.episode as u64);
            w.u64(r.steps as u64);
            w.u64(r.stage as u64);
            w.u64(r.rewards.len() as u64);
            for i in 0..r.rewards.len() {
                w.u64(r.rewards[i].to_bits());
                w.u64(r.captures[i] as u64);
                w.u64(r.near_steps[i] as u64);
                w.bytes(r.ends[i].as_bytes());
                for t in r.terms[i] {
                    w.u64(t.to_bits());
                }
                w.u64(r.shaping[i].to_bits());
            }
        }
        write(&dir.join("state.bin"), &w.0)
    }
}

/// Counters of a resumed training.
pub(super) struct Resumed {
    pub(super) round: u32,
    pub(super) steps: usize,
    pub(super) credit: f64,
    pub(super) act_draws: u64,
    pub(super) history: Vec<EpisodeRecord>,
}

pub(super) fn restore(
    dir: &Path,
    agents: &mut Learners,
    buffers: &mut [Replay],
    rng: &mut ChaCha8Rng,
) -> Result<Resumed, String> {
    use crate::checkpoint::{get_rng, read, Reader};
    let path = dir.join("state.bin");
    let bytes = read(&path)?;
    let what = path.display().to_string();
    if bytes.len() < 8 || &bytes[..8] != STATE_MAGIC {
        return Err(format!("{what}: not a MAISAC checkpoint"));
    }
    let mut r = Reader::new(&bytes[8..], what.clone());
    let format = r.u64()?;
    if format != crate::checkpoint::FORMAT as u64 {
        return Err(format!("{what}: checkpoint format {format}, this build reads {}", crate::checkpoint::FORMAT));
    }
    let round = r.u64()? as u32;
    let steps = r.u64()? as usize;
    let credit = f64::from_bits(r.u64()?);
    let draws = r.u64()?;
    let act_draws = r.u64()?;
    *rng = get_rng(&mut r)?;
    let nb = r.u64()? as usize;
    if nb != buffers.len() {
        return Err(format!("{what}: {nb} replay buffers saved, {} expected", buffers.len()));
    }
    for b in buffers.iter_mut() {
        b.get_state(&mut r)?;
    }
    let nh = r.u64()? as usize;
    let mut history = Vec::with_capacity(nh);
    for _ in 0..nh {
        let episode = r.u64()? as u32;
        let steps = r.u64()? as u32;
        let stage = r.u64()? as u8;
        let n = r.u64()? as usize;
        let mut rec = EpisodeRecord {
            episode,
            steps,
            rewards: Vec::with_capacity(n),
            captures: Vec::with_capacity(n),
            near_steps: Vec::with_capacity(n),
            ends: Vec::with_capacity(n),
            terms: Vec::with_capacity(n),
            shaping: Vec::with_capacity(n),
            stage,
        };
        for _ in 0..n {
            rec.rewards.push(f64::from_bits(r.u64()?));
            rec.captures.push(r.u64()? as u32);
            rec.near_steps.push(r.u64()? as u32);
            let end = std::str::from_utf8(r.bytes()?).map_err(|e| format!("{what}: {e}"))?;
            rec.ends.push(intern_end(end));
            let mut t = [0.0; 4];
            for x in t.iter_mut() {
                *x = f64::from_bits(r.u64()?);
            }
            rec.terms.push(t);
            rec.shaping.push(f64::from_bits(r.u64()?));
        }
        history.push(rec);
    }
    r.done()?;
    for (k, (ens, _)) in agents.groups.iter_mut().enumerate() {
        ens.load_state(dir, &format!("group{k}"))?;
    }
    crate::resume_draws(draws);
    Ok(Resumed { round, steps, credit, act_draws, history })
}
