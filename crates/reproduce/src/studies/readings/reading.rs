//! A reading of zeta and beta: section 4's, or the values of figs. 22-26, and which figures it
//! applies to.

use rotorsweep_spec::AxisParam;

use crate::markdown::fmt_x;
use crate::run::preset_spec;

use super::super::shared::*;

/// The diagrams this study recomputes under the alternate reading: every diagram of figs. 1-21
/// and 27-29 (fig. 2 is fig. 1 at N = 300; figs. 22 and 26 already use zeta = 0.06 and beta =
/// 0.3, or sweep zeta, so they are not re-read).
pub const READING_DIAGRAMS: &[&str] = &[
    "fig1", "fig2", "fig3", "fig12a", "fig12b", "fig12c", "fig27a", "fig27b", "fig27c", "fig27d",
];

/// The single-point figures this study recomputes under the alternate reading (figs. 23-25 set
/// zeta and beta themselves).
pub const READING_SINGLES: &[&str] = &[
    "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig13", "fig14", "fig15",
    "fig16", "fig17", "fig18", "fig19", "fig20", "fig21", "fig28", "fig29",
];

/// One reading of the parameters the paper's figures leave to section 4: the damping ratio
/// zeta, and the eccentricity ratio beta where a figure does not set beta itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// Damping ratio zeta.
    pub zeta: f64,
    /// Eccentricity ratio beta (kept at the figure's own value when beta is its axis).
    pub beta: f64,
}

impl Reading {
    /// Section 4's reading, the one every figure of the main report uses: zeta and beta derived
    /// in full precision from the paper's physical set.
    pub fn section_4() -> Reading {
        Reading {
            zeta: Physical::PAPER.zeta(),
            beta: Physical::PAPER.beta(),
        }
    }

    /// The values of figs. 22-26 (zeta = 0.06, beta = 0.3), read from fig. 26's preset, the one
    /// figure that fixes both.
    pub fn figs_22_to_26() -> Result<Reading, ReproduceError> {
        let spec = preset_spec("fig26")?;
        if spec.point_count() == 0 {
            return Err(ReproduceError::NotASweep("fig26".into()));
        }
        let m = spec.point(0).model;
        Ok(Reading {
            zeta: m.zeta,
            beta: m.beta,
        })
    }

    /// Puts this reading on a point of a figure whose own axis is `own`: zeta always, beta
    /// unless the figure sets beta itself (fig. 27 sweeps it, figs. 28 and 29 fix it).
    pub fn apply(&self, p: &mut PointParams, own: AxisParam) {
        AxisParam::Zeta.apply(&mut p.model, self.zeta);
        if own != AxisParam::Beta {
            AxisParam::Beta.apply(&mut p.model, self.beta);
        }
    }

    /// "zeta = 0.06, beta = 0.3".
    pub fn label(&self) -> String {
        format!("zeta = {}, beta = {}", fmt_x(self.zeta), fmt_x(self.beta))
    }
}

/// The parameter that preset `preset` itself varies (its axis).
pub fn own_axis(preset: &str) -> Result<AxisParam, ReproduceError> {
    preset_spec(preset)?
        .sweep
        .first()
        .map(|a| a.param)
        .ok_or_else(|| ReproduceError::NotASweep(preset.to_owned()))
}
