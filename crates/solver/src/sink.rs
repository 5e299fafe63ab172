//! Where the results go while the run goes: the [`Sink`] trait and the in-memory [`Memory`].

use crate::Event;

/// Receives results while the run goes.
pub trait Sink {
    /// Called once with the output names and units.
    fn header(&mut self, names: &[String], units: &[String]) -> std::io::Result<()>;
    /// One row at time `t`.
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()>;
    /// An event happened (already in the summary too).
    fn event(&mut self, _e: &Event) -> std::io::Result<()> {
        Ok(())
    }
    /// Whether the sink takes rows at all (a [`crate::Session`] computes outputs on request
    /// instead). Default: true.
    fn wants_rows(&self) -> bool {
        true
    }
    /// The run ended (successfully or not): flush, or write what was buffered. An error here fails
    /// a run that had succeeded ([`SolveError::Io`](crate::SolveError::Io)).
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn header(&mut self, names: &[String], units: &[String]) -> std::io::Result<()> {
        (**self).header(names, units)
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        (**self).row(t, values)
    }
    fn event(&mut self, e: &Event) -> std::io::Result<()> {
        (**self).event(e)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        (**self).finish()
    }
    fn wants_rows(&self) -> bool {
        (**self).wants_rows()
    }
}

/// Collects everything in memory (tests, `compare`).
#[derive(Debug, Default, Clone)]
pub struct Memory {
    /// Output names.
    pub names: Vec<String>,
    /// Output units.
    pub units: Vec<String>,
    /// Times.
    pub t: Vec<f64>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

impl Memory {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

impl Sink for Memory {
    fn header(&mut self, names: &[String], units: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        self.units = units.to_vec();
        Ok(())
    }
    fn row(&mut self, t: f64, values: &[f64]) -> std::io::Result<()> {
        self.t.push(t);
        self.rows.push(values.to_vec());
        Ok(())
    }
}
