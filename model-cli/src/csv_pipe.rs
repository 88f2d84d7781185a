//! CSV rows formatted and written on a second thread while the run integrates.
//!
//! Over 1000 s sampled every 10 ms a trajectory is 100 001 rows of shortest
//! round-trip decimals; formatting and writing them took about a third of `limb
//! simulate`'s time on one core. Here the run only copies each row's numbers into a
//! batch; full batches go through a bounded channel to a writer thread that formats
//! them (the same text as `write_csv_row`) and writes them in large blocks. The run
//! never waits for the disk unless the writer falls [`QUEUE`] batches behind, and the
//! memory stays bounded.
//!
//! An I/O error stops the writer; the next batch the run hands over is refused, which
//! ends the run, and [`stream_csv`] returns the writer's own error.

use std::io::{self, Write};
use std::sync::mpsc::{self, Receiver, SyncSender};

use model_core::simulate::{push_csv_row, SampleRow, SampleSink, SinkError};

/// Rows per batch handed to the writer thread.
const BATCH_ROWS: usize = 1024;
/// Batches in flight before the run waits for the writer.
const QUEUE: usize = 8;
/// Bytes of text collected before each write.
const BLOCK_BYTES: usize = 1 << 16;

/// The run's end of the pipe: a [`SampleSink`] that batches the rows' numbers.
pub struct CsvRows {
    /// Numbers per row, from the first row.
    columns: usize,
    batch: Vec<f64>,
    to_writer: Option<SyncSender<(usize, Vec<f64>)>>,
    /// Batches the writer has emptied, for reuse.
    recycled: Receiver<Vec<f64>>,
}

impl CsvRows {
    /// Hands the current batch to the writer; an error if it has stopped.
    fn hand_over(&mut self) -> Result<(), SinkError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let next = self
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(self.batch.capacity()));
        let full = std::mem::replace(&mut self.batch, next);
        match &self.to_writer {
            Some(tx) if tx.send((self.columns, full)).is_ok() => Ok(()),
            _ => Err("the trajectory's writer stopped (its error follows)".into()),
        }
    }
}

impl SampleSink for CsvRows {
    fn sample(&mut self, row: &SampleRow<'_>) -> Result<(), SinkError> {
        let before = self.batch.len();
        row.push_values(&mut self.batch);
        if self.columns == 0 {
            self.columns = self.batch.len() - before;
        }
        if self.batch.len() >= BATCH_ROWS * self.columns {
            self.hand_over()?;
        }
        Ok(())
    }
}

/// Runs `run` with a [`CsvRows`] sink whose rows a second thread formats and writes to
/// `w` (which is flushed at the end). Returns what `run` returned and the writer's
/// result: an I/O error there is the cause of any sink error the run reports.
pub fn stream_csv<R>(
    w: &mut (dyn Write + Send),
    run: impl FnOnce(&mut CsvRows) -> R,
) -> (R, io::Result<()>) {
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::sync_channel::<(usize, Vec<f64>)>(QUEUE);
        let (give_back, recycled) = mpsc::channel::<Vec<f64>>();
        let writer = scope.spawn(move || write_batches(w, rx, give_back));
        let mut rows = CsvRows {
            columns: 0,
            batch: Vec::new(),
            to_writer: Some(tx),
            recycled,
        };
        let result = run(&mut rows);
        // The last, partial batch; a refusal means the writer failed and says why.
        let _ = rows.hand_over();
        rows.to_writer = None;
        let written = writer
            .join()
            .unwrap_or_else(|_| Err(io::Error::other("the trajectory's writer panicked")));
        (result, written)
    })
}

/// The writer thread: formats each batch into blocks of text and writes them.
fn write_batches(
    w: &mut (dyn Write + Send),
    batches: Receiver<(usize, Vec<f64>)>,
    give_back: mpsc::Sender<Vec<f64>>,
) -> io::Result<()> {
    let mut text = Vec::with_capacity(BLOCK_BYTES + 4096);
    for (columns, mut batch) in batches {
        for row in batch.chunks(columns.max(1)) {
            push_csv_row(&mut text, row.iter().copied());
            if text.len() >= BLOCK_BYTES {
                w.write_all(&text)?;
                text.clear();
            }
        }
        batch.clear();
        // The run may have finished and dropped its end: nothing to recycle then.
        let _ = give_back.send(batch);
    }
    w.write_all(&text)?;
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_core::simulate::write_csv_row;

    fn row<'a>(k: usize, q: &'a [f64], w: &'a [f64]) -> SampleRow<'a> {
        SampleRow {
            t: k as f64 * 0.01,
            q,
            w,
            energy: -1.0 / (k as f64 + 3.0),
            // Joint columns too, so that their order is checked against `values`.
            torque: &[0.25, -3.5],
            work: &[1e-3, 2.0e5],
        }
    }

    #[test]
    fn the_piped_text_is_that_of_write_csv_row_row_by_row() {
        // Enough rows for several batches and blocks, and a partial last batch.
        let n = 3 * BATCH_ROWS + 17;
        let mut expected = Vec::new();
        let mut piped = Vec::new();
        let (sent, written) = stream_csv(&mut piped, |sink| {
            for k in 0..n {
                let (q, w) = ([0.1 * k as f64, -1e-7 / (k as f64 + 1.0)], [1.5, k as f64]);
                write_csv_row(&mut expected, &row(k, &q, &w)).unwrap();
                sink.sample(&row(k, &q, &w))
                    .expect("the writer takes the row");
            }
            n
        });
        written.expect("writes to memory");
        assert_eq!(sent, n);
        assert_eq!(piped, expected);
    }

    /// A writer that fails after `left` bytes.
    struct Failing {
        left: usize,
    }

    impl Write for Failing {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if buf.len() > self.left {
                return Err(io::Error::other("disk full"));
            }
            self.left -= buf.len();
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_write_error_stops_the_run_and_is_returned() {
        let mut out = Failing { left: 1000 };
        let (refused_at, written) = stream_csv(&mut out, |sink| {
            (0..1_000_000).find(|&k| sink.sample(&row(k, &[0.3, 0.2], &[0.0, 1.0])).is_err())
        });
        let k = refused_at.expect("the sink refuses a row once the writer has failed");
        assert!(k < 1_000_000);
        let e = written.expect_err("the writer's error comes back");
        assert_eq!(e.to_string(), "disk full");
    }
}
