//! The whole state of a MAISAC training between two rounds of games, written to a folder and
//! read back, so that a training killed (a cluster's time limit, a preemption, SIGKILL) goes
//! on from its last checkpoint and ends with the bytes of an uninterrupted run: the networks,
//! target networks and temperatures (safetensors, exact), the fused Adam's moments and step
//! counts, every replay buffer with its sampling generator, the exploration generator, the
//! number of torch draws so far of the updates and of the act pass (see [`crate::draw`]), the
//! step and update counters and the episode records. Everything else a round uses is rebuilt
//! from the seed (each game is reset from its episode's seed).

use std::path::Path;

use rand_chacha::ChaCha8Rng;

/// Version of the folder's layout; a checkpoint of another version is not resumed from (2: the
/// draws of the games' thread, see [`crate::on_stream`]).
pub const FORMAT: u32 = 2;

/// Little-endian bytes being written.
#[derive(Default)]
pub(crate) struct Writer(pub Vec<u8>);

impl Writer {
    pub fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    pub fn u128(&mut self, x: u128) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    pub fn f32s(&mut self, xs: &[f32]) {
        self.u64(xs.len() as u64);
        self.0.reserve(xs.len() * 4);
        for x in xs {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
}

/// Little-endian bytes being read; every read checks the length.
pub(crate) struct Reader<'a> {
    b: &'a [u8],
    at: usize,
    what: String,
}

impl<'a> Reader<'a> {
    pub fn new(b: &'a [u8], what: impl Into<String>) -> Self {
        Self { b, at: 0, what: what.into() }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len());
        let Some(end) = end else {
            return Err(format!("{}: truncated at byte {} (wanted {n} more)", self.what, self.at));
        };
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    pub fn u128(&mut self) -> Result<u128, String> {
        Ok(u128::from_le_bytes(self.take(16)?.try_into().expect("16 bytes")))
    }
    pub fn f32s_into(&mut self, out: &mut [f32]) -> Result<(), String> {
        let n = self.u64()? as usize;
        if n != out.len() {
            return Err(format!("{}: {n} values saved, {} expected", self.what, out.len()));
        }
        let b = self.take(n * 4)?;
        for (o, c) in out.iter_mut().zip(b.chunks_exact(4)) {
            *o = f32::from_le_bytes(c.try_into().expect("4 bytes"));
        }
        Ok(())
    }
    pub fn bytes(&mut self) -> Result<&'a [u8], String> {
        let n = self.u64()? as usize;
        self.take(n)
    }
    pub fn done(&self) -> Result<(), String> {
        if self.at != self.b.len() {
            return Err(format!("{}: {} bytes left over", self.what, self.b.len() - self.at));
        }
        Ok(())
    }
}

/// A ChaCha generator's position.
pub(crate) fn put_rng(w: &mut Writer, r: &ChaCha8Rng) {
    w.bytes(&r.get_seed());
    w.u64(r.get_stream());
    w.u128(r.get_word_pos());
}

/// A ChaCha generator at the position [`put_rng`] wrote.
pub(crate) fn get_rng(r: &mut Reader<'_>) -> Result<ChaCha8Rng, String> {
    use rand::SeedableRng;
    let seed: [u8; 32] = r.bytes()?.try_into().map_err(|_| "a generator's seed is not 32 bytes".to_string())?;
    let mut g = ChaCha8Rng::from_seed(seed);
    g.set_stream(r.u64()?);
    g.set_word_pos(r.u128()?);
    Ok(g)
}

/// Save every variable of `vs` (safetensors: the exact bytes).
pub(crate) fn save_vs(vs: &tch::nn::VarStore, path: &Path) -> Result<(), String> {
    vs.save(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Copy the variables saved at `path` into `vs`, by name and shape, leaving `vs` as trainable
/// (or frozen) as it was.
pub(crate) fn load_vs(vs: &mut tch::nn::VarStore, path: &Path) -> Result<(), String> {
    let saved: std::collections::HashMap<String, tch::Tensor> =
        tch::Tensor::read_safetensors(path).map_err(|e| format!("{}: {e}", path.display()))?.into_iter().collect();
    tch::no_grad(|| {
        for (name, mut var) in vs.variables() {
            let src = saved.get(&name).ok_or_else(|| format!("{}: no tensor '{name}'", path.display()))?;
            if src.size() != var.size() {
                return Err(format!("{}: {name}: saved {:?}, expected {:?}", path.display(), src.size(), var.size()));
            }
            var.copy_(src);
        }
        Ok(())
    })
}

/// Write `bytes` to `path`.
pub(crate) fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Read `path`.
pub(crate) fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}
