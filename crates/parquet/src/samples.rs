//! The long ("tidy") table: one row per Poincare sample of every point with a result, the
//! columns of samples.csv (`rotorsweep_spec::output::tidy_header`) with their proper types.
//! A failed point has no sample, so no row.

use parquet::data_type::ByteArray;
use rotorsweep_spec::JobSpec;

use crate::columns::{ColumnData, Encoding, Required};
use crate::table::{int32, int64, Columns, Point};
use crate::Error;

use crate::GROUP_ROWS;

/// The buffered rows of the tidy table, one field per column.
pub(crate) struct SampleColumns {
    rows: usize,
    index: Required<i64>,
    s: Required<f64>,
    alpha: Required<f64>,
    beta: Required<f64>,
    zeta: Required<f64>,
    f: Required<f64>,
    regime: Required<ByteArray>,
    /// The kept period the sample belongs to, from 0.
    sample: Required<i32>,
    x: Required<f64>,
    xdot: Required<f64>,
    y: Required<f64>,
    ydot: Required<f64>,
}

impl SampleColumns {
    /// The columns (the same for every job).
    pub(crate) fn new(_spec: &JobSpec) -> SampleColumns {
        use Encoding::{Dictionary, Plain};
        // A point's parameters, index and regime repeat on each of its rows: a dictionary
        // (with its run-length encoded indices) stores them nearly once per point.
        SampleColumns {
            rows: 0,
            index: Required::new(Dictionary),
            s: Required::new(Dictionary),
            alpha: Required::new(Dictionary),
            beta: Required::new(Dictionary),
            zeta: Required::new(Dictionary),
            f: Required::new(Dictionary),
            regime: Required::new(Dictionary),
            sample: Required::new(Dictionary),
            x: Required::new(Plain),
            xdot: Required::new(Plain),
            y: Required::new(Plain),
            ydot: Required::new(Plain),
        }
    }
}

impl Columns for SampleColumns {
    fn columns(&mut self) -> Vec<(&'static str, &mut dyn ColumnData)> {
        vec![
            ("index", &mut self.index),
            ("s", &mut self.s),
            ("alpha", &mut self.alpha),
            ("beta", &mut self.beta),
            ("zeta", &mut self.zeta),
            ("f", &mut self.f),
            ("regime", &mut self.regime),
            ("sample", &mut self.sample),
            ("x", &mut self.x),
            ("xdot", &mut self.xdot),
            ("y", &mut self.y),
            ("ydot", &mut self.ydot),
        ]
    }

    fn push(&mut self, point: &Point<'_>) -> Result<(), Error> {
        let Some(r) = point.result else {
            return Ok(());
        };
        let m = &point.params.model;
        let index = int64("index", point.index)?;
        // One label's bytes, shared by the point's rows (a reference count, not a copy each).
        let regime = ByteArray::from(r.regime.kind.label().into_bytes());
        let q = &r.poincare;
        for k in 0..q.len() {
            self.index.push(index);
            self.s.push(m.s);
            self.alpha.push(m.alpha);
            self.beta.push(m.beta);
            self.zeta.push(m.zeta);
            self.f.push(m.f);
            self.regime.push(regime.clone());
            self.sample.push(int32("sample", k)?);
            self.x.push(q.x[k]);
            self.xdot.push(q.xdot[k]);
            self.y.push(q.y[k]);
            self.ydot.push(q.ydot[k]);
        }
        self.rows += q.len();
        Ok(())
    }

    fn rows(&self) -> usize {
        self.rows
    }

    fn full(&self) -> bool {
        self.rows >= GROUP_ROWS
    }

    fn emptied(&mut self) {
        self.rows = 0;
    }
}
