//! The trajectory writer: rows in, Parquet batches of [`crate::schema`] out, with the file's
//! key-value metadata; a file is published by one rename when it is finished.

use super::*;

#[derive(Default)]
struct Columns {
    episode: UInt32Builder,
    agent: UInt16Builder,
    role: StringBuilder,
    step: UInt32Builder,
    f64s: [Float64Builder; 18],
    obs: ListBuilder<Float32Builder>,
    terminated: BooleanBuilder,
    truncated: BooleanBuilder,
    end_reason: StringBuilder,
    captures: UInt32Builder,
    final_obs: ListBuilder<Float32Builder>,
    len: usize,
}

/// Streams rows into a Parquet file; `finish` publishes it atomically.
pub struct TrajectoryWriter {
    dest: PathBuf,
    tmp: PathBuf,
    writer: Option<ArrowWriter<File>>,
    cols: Columns,
    rows: u64,
}

/// Rows buffered before a record batch is written.
const BATCH_ROWS: usize = 65_536;

impl TrajectoryWriter {
    /// Start a file at `dest`, with `metadata` stored as Parquet key-value metadata.
    pub fn create(dest: &Path, metadata: Vec<(String, String)>) -> Result<Self> {
        let io = |source| Error::Io { path: dest.to_path_buf(), source };
        if let Some(dir) = dest.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let name = dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let tmp = dest.with_file_name(format!(".{name}.{}.partial", std::process::id()));
        let file = File::create(&tmp).map_err(|source| Error::Io { path: tmp.clone(), source })?;
        let kv = metadata.into_iter().map(|(k, v)| KeyValue::new(k, v)).collect();
        let props =
            WriterProperties::builder().set_compression(Compression::SNAPPY).set_key_value_metadata(Some(kv)).build();
        let writer = ArrowWriter::try_new(file, schema(), Some(props))
            .map_err(|source| Error::Parquet { path: tmp.clone(), source })?;
        Ok(Self { dest: dest.to_path_buf(), tmp, writer: Some(writer), cols: Columns::default(), rows: 0 })
    }

    /// Append one row.
    pub fn push(&mut self, r: &Row<'_>) -> Result<()> {
        let c = &mut self.cols;
        c.episode.append_value(r.episode);
        c.agent.append_value(r.agent);
        c.role.append_value(r.role);
        c.step.append_value(r.step);
        let vals = [
            r.t,
            r.x,
            r.y,
            r.heading,
            r.surge,
            r.sway,
            r.yaw_rate,
            r.current_x,
            r.current_y,
            r.action_v,
            r.action_w,
            r.reward,
            r.return_to_go,
            r.clearance,
            r.reward_terms[0],
            r.reward_terms[1],
            r.reward_terms[2],
            r.reward_terms[3],
        ];
        for (b, v) in c.f64s.iter_mut().zip(vals) {
            b.append_value(v);
        }
        c.obs.values().append_slice(r.obs);
        c.obs.append(true);
        c.terminated.append_value(r.terminated);
        c.truncated.append_value(r.truncated);
        c.end_reason.append_option(r.end_reason);
        c.captures.append_value(r.captures);
        match r.final_obs {
            Some(o) => {
                c.final_obs.values().append_slice(o);
                c.final_obs.append(true);
            }
            None => c.final_obs.append(false),
        }
        c.len += 1;
        self.rows += 1;
        if c.len >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<()> {
        if self.cols.len == 0 {
            return Ok(());
        }
        let c = &mut self.cols;
        // The f64 builders are in schema order; the other columns sit between them.
        let mut f = c.f64s.iter_mut().map(|b| Arc::new(b.finish()) as ArrayRef);
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(c.episode.finish()),
            Arc::new(c.agent.finish()),
            Arc::new(c.role.finish()),
            Arc::new(c.step.finish()),
        ];
        columns.extend(f.by_ref().take(9)); // t .. current_y
        columns.push(Arc::new(c.obs.finish()));
        columns.extend(f.by_ref().take(4)); // action_v, action_w, reward, return_to_go
        columns.push(Arc::new(c.terminated.finish()));
        columns.push(Arc::new(c.truncated.finish()));
        columns.push(Arc::new(c.end_reason.finish()));
        columns.push(Arc::new(c.captures.finish()));
        columns.extend(f); // clearance, the reward's terms
        columns.push(Arc::new(c.final_obs.finish()));
        c.len = 0;
        let batch = RecordBatch::try_new(schema(), columns)
            .map_err(|source| Error::Arrow { path: self.tmp.clone(), source })?;
        let w = self.writer.as_mut().expect("writer is open until finish");
        w.write(&batch).map_err(|source| Error::Parquet { path: self.tmp.clone(), source })
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Write the footer, fsync and rename the file into place; returns the row count.
    pub fn finish(mut self) -> Result<u64> {
        self.flush()?;
        let w = self.writer.take().expect("writer is open until finish");
        let file = w.into_inner().map_err(|source| Error::Parquet { path: self.tmp.clone(), source })?;
        file.sync_all().map_err(|source| Error::Io { path: self.tmp.clone(), source })?;
        drop(file);
        std::fs::rename(&self.tmp, &self.dest).map_err(|source| Error::Io { path: self.dest.clone(), source })?;
        Ok(self.rows)
    }
}

impl Drop for TrajectoryWriter {
    fn drop(&mut self) {
        // An unfinished file never reaches its destination.
        let _ = std::fs::remove_file(&self.tmp);
    }
}
