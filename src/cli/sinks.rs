//! Where `simulate` sends a run: the results file (CSV streamed, or a MAT file written when the
//! run ends), the event log, and memory for the plot, all fed by one [`Fanout`].

use std::fs::File;
use std::io::{BufWriter, Write};
use std::time::{Duration, Instant};

use crate::analysis::mat::{self, MatResults};
use crate::solver::{Event, Sink};

/// Written rows reach the file at least this often, so that what was computed survives a crash.
const FLUSH_EVERY: Duration = Duration::from_secs(1);

/// Streams rows to a CSV file: `t` and one column per output.
pub(super) struct CsvSink {
    out: csv::Writer<BufWriter<File>>,
    row: Vec<String>,
    last_flush: Instant,
}

impl CsvSink {
    pub(super) fn new(file: BufWriter<File>) -> Self {
        CsvSink { out: csv::Writer::from_writer(file), row: Vec::new(), last_flush: Instant::now() }
    }
}

impl Sink for CsvSink {
    fn header(&mut self, names: &[String], _units: &[String]) -> std::io::Result<()> {
        let mut h = vec!["t".to_string()];
        h.extend(names.iter().cloned());
        self.out.write_record(&h)?;
        Ok(())
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.row.clear();
        self.row.push(format!("{t:.9}"));
        self.row.extend(values.iter().map(|v| format!("{v:.12e}")));
        self.out.write_record(&self.row)?;
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            self.out.flush()?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// The event log as CSV: `t,component,event,direction`. It flushes on the rows' clock too, so
/// that an event is in the file a second after it happened even when no other follows.
pub(super) struct EventCsv {
    out: csv::Writer<BufWriter<File>>,
    last_flush: Instant,
}

impl EventCsv {
    pub(super) fn new(file: BufWriter<File>) -> Self {
        EventCsv { out: csv::Writer::from_writer(file), last_flush: Instant::now() }
    }
}

impl Sink for EventCsv {
    fn header(&mut self, _names: &[String], _units: &[String]) -> std::io::Result<()> {
        self.out.write_record(["t", "component", "event", "direction"])?;
        Ok(())
    }
    fn row(&mut self, _t: f64, _values: &[f64]) -> std::io::Result<()> {
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            self.out.flush()?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }
    fn event(&mut self, e: &Event) -> std::io::Result<()> {
        let dir = match e.direction {
            1 => "rising",
            -1 => "falling",
            _ => "time",
        };
        self.out.write_record([
            format!("{:.12}", e.t),
            e.component.clone(),
            e.event.clone(),
            dir.to_string(),
        ])?;
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// Collects the run and writes it as a MATLAB Level 5 MAT-file ([`mat`]) when the run ends,
/// whether it completed, failed or was interrupted: the file then holds the rows so far. Until
/// then the file is empty (a v5 variable's size comes before its data).
pub(super) struct MatSink {
    file: Option<BufWriter<File>>,
    results: MatResults,
    description: String,
}

impl MatSink {
    /// `description` goes into the file's header text.
    pub(super) fn new(file: BufWriter<File>, description: String) -> Self {
        MatSink { file: Some(file), results: MatResults::default(), description }
    }
}

impl Sink for MatSink {
    fn header(&mut self, names: &[String], units: &[String]) -> std::io::Result<()> {
        self.results.names = names.to_vec();
        self.results.units = units.to_vec();
        self.results.columns = vec![Vec::new(); names.len()];
        Ok(())
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.results.t.push(t);
        for (col, &v) in self.results.columns.iter_mut().zip(values) {
            col.push(v);
        }
        Ok(())
    }
    fn event(&mut self, e: &Event) -> std::io::Result<()> {
        let r = &mut self.results;
        r.event_t.push(e.t);
        r.event_component.push(e.component.clone());
        r.event_text.push(e.event.clone());
        r.event_direction.push(f64::from(e.direction.signum()));
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        match self.file.take() {
            Some(mut f) => {
                mat::write_results(&mut f, &self.results, &self.description)?;
                f.flush()
            }
            None => Ok(()),
        }
    }
}

/// Sends the run to every sink in order; the first error stops it.
pub(super) struct Fanout<'a>(pub(super) Vec<&'a mut dyn Sink>);

impl Sink for Fanout<'_> {
    fn header(&mut self, names: &[String], units: &[String]) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|s| s.header(names, units))
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|s| s.row(t, values))
    }
    fn event(&mut self, e: &Event) -> std::io::Result<()> {
        self.0.iter_mut().try_for_each(|s| s.event(e))
    }
    /// Every sink is finished, also after one failed (each has a file to complete); the first
    /// error is returned.
    fn finish(&mut self) -> std::io::Result<()> {
        let mut result = Ok(());
        for s in &mut self.0 {
            let r = s.finish();
            if result.is_ok() {
                result = r;
            }
        }
        result
    }
}
