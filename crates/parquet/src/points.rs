//! The points table: one row per finished point, the columns of points.csv
//! (`rotorsweep_spec::output::csv_header`) with their proper types, and the Poincare X and Y
//! samples as lists of doubles instead of `;`-joined text.

use parquet::data_type::ByteArray;
use rotorsweep_kernel::{RegimeKind, Status};
use rotorsweep_spec::JobSpec;

use crate::columns::{ColumnData, Encoding, List, Optional, Required};
use crate::table::{finite, int32, int64, Columns, Point};
use crate::Error;

use crate::{GROUP_POINTS, GROUP_VALUES};

/// The buffered rows of the points table, one field per column.
pub(crate) struct PointColumns {
    rows: usize,
    index: Required<i64>,
    status: Required<ByteArray>,
    s: Required<f64>,
    alpha: Required<f64>,
    beta: Required<f64>,
    zeta: Required<f64>,
    f: Required<f64>,
    regime: Optional<ByteArray>,
    period: Optional<i32>,
    lle: Optional<f64>,
    max_r: Optional<f64>,
    rub_fraction: Optional<f64>,
    x: List<f64>,
    y: List<f64>,
    /// A continuation job's points: "up" or "down".
    branch: Option<Optional<ByteArray>>,
    /// A basin job's points: the sample j of the initial state.
    sample: Option<Optional<i64>>,
    /// The server's points: who computed each (the worker, and the user it acted for).
    computed_by: Option<(Optional<ByteArray>, Optional<ByteArray>)>,
    /// A job of the convergence mode: the periods its phase ran, its last residual, whether it
    /// converged (`rotorsweep_spec::output::CONVERGENCE_COLUMNS`, after the others as in the CSV).
    convergence: Option<(Optional<i64>, Optional<f64>, Optional<bool>)>,
}

impl PointColumns {
    /// The columns of `spec`'s points; `provenance` adds the two `computed_by_*` columns.
    pub(crate) fn new(spec: &JobSpec, provenance: bool) -> PointColumns {
        use Encoding::{Dictionary, Plain};
        PointColumns {
            rows: 0,
            index: Required::new(Plain),
            status: Required::new(Dictionary),
            s: Required::new(Dictionary),
            alpha: Required::new(Dictionary),
            beta: Required::new(Dictionary),
            zeta: Required::new(Dictionary),
            f: Required::new(Dictionary),
            regime: Optional::new(Dictionary),
            period: Optional::new(Dictionary),
            lle: Optional::new(Plain),
            max_r: Optional::new(Plain),
            rub_fraction: Optional::new(Plain),
            x: List::new(Plain),
            y: List::new(Plain),
            branch: spec.continuation().map(|_| Optional::new(Dictionary)),
            sample: spec.basins().map(|_| Optional::new(Dictionary)),
            computed_by: provenance.then(|| (Optional::new(Dictionary), Optional::new(Dictionary))),
            convergence: spec.numerics.converge_options().map(|_| {
                (
                    Optional::new(Dictionary),
                    Optional::new(Plain),
                    Optional::new(Plain),
                )
            }),
        }
    }
}

impl Columns for PointColumns {
    fn columns(&mut self) -> Vec<(&'static str, &mut dyn ColumnData)> {
        let mut c: Vec<(&'static str, &mut dyn ColumnData)> = vec![
            ("index", &mut self.index),
            ("status", &mut self.status),
            ("s", &mut self.s),
            ("alpha", &mut self.alpha),
            ("beta", &mut self.beta),
            ("zeta", &mut self.zeta),
            ("f", &mut self.f),
            ("regime", &mut self.regime),
            ("period", &mut self.period),
            ("lle", &mut self.lle),
            ("max_r", &mut self.max_r),
            ("rub_fraction", &mut self.rub_fraction),
            ("x", &mut self.x),
            ("y", &mut self.y),
        ];
        if let Some(b) = &mut self.branch {
            c.push(("branch", b));
        }
        if let Some(j) = &mut self.sample {
            c.push(("sample", j));
        }
        if let Some((worker, user)) = &mut self.computed_by {
            c.push(("computed_by_worker", worker));
            c.push(("computed_by_user", user));
        }
        if let Some((periods, residual, converged)) = &mut self.convergence {
            c.push(("converge_periods", periods));
            c.push(("converge_residual", residual));
            c.push(("converged", converged));
        }
        c
    }

    fn push(&mut self, point: &Point<'_>) -> Result<(), Error> {
        let m = &point.params.model;
        self.index.push(int64("index", point.index)?);
        self.status
            .push(ByteArray::from(match point.result.map(|r| r.status) {
                None => "failed",
                Some(Status::Ok) => "ok",
                Some(Status::Diverged { .. }) => "diverged",
            }));
        self.s.push(m.s);
        self.alpha.push(m.alpha);
        self.beta.push(m.beta);
        self.zeta.push(m.zeta);
        self.f.push(m.f);
        match point.result {
            // A failed point: status "failed", nulls, and empty Poincare lists (its JSON's []).
            None => {
                self.regime.push(None);
                self.period.push(None);
                self.lle.push(None);
                self.max_r.push(None);
                self.rub_fraction.push(None);
                self.x.push(&[]);
                self.y.push(&[]);
            }
            Some(r) => {
                self.regime
                    .push(Some(ByteArray::from(r.regime.kind.label().into_bytes())));
                self.period.push(match r.regime.kind {
                    RegimeKind::Periodic(p) => Some(int32("period", p)?),
                    _ => None,
                });
                self.lle.push(r.lle.and_then(finite));
                self.max_r.push(finite(r.max_r));
                self.rub_fraction.push(finite(r.rub_fraction));
                self.x.push(&r.poincare.x);
                self.y.push(&r.poincare.y);
            }
        }
        if let Some(b) = &mut self.branch {
            b.push(point.tag.branch.map(|b| ByteArray::from(b.name())));
        }
        if let Some(j) = &mut self.sample {
            j.push(point.tag.sample.map(i64::from));
        }
        if let Some((worker, user)) = &mut self.computed_by {
            worker.push(point.computed_by.map(|c| ByteArray::from(c.worker)));
            user.push(point.computed_by.and_then(|c| c.user).map(ByteArray::from));
        }
        if let Some((periods, residual, converged)) = &mut self.convergence {
            // Null for a failed point, as the CSV's empty cells.
            let c = point.result.and_then(|r| r.convergence);
            periods.push(match c {
                Some(c) => Some(int64("converge_periods", c.periods as u64)?),
                None => None,
            });
            residual.push(c.and_then(|c| c.residual).and_then(finite));
            converged.push(c.map(|c| c.converged));
        }
        self.rows += 1;
        Ok(())
    }

    fn rows(&self) -> usize {
        self.rows
    }

    fn full(&self) -> bool {
        self.rows >= GROUP_POINTS || self.x.elements() + self.y.elements() >= GROUP_VALUES
    }

    fn emptied(&mut self) {
        self.rows = 0;
    }
}
