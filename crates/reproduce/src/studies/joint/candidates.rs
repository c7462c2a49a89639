//! The readings the joint study tries: which zeta and beta the figures that leave them to
//! section 4 were drawn with, which damping scale multiplies D^alpha, and the friction
//! coefficient f the paper never states. Each reading is applied to a preset's points the same
//! way, so that a reading is one experiment for every figure.

use rotorsweep_kernel::{DampingScale, Physical, PointParams, DEFAULT_FRICTION};

use crate::markdown::fmt_x;
use crate::studies::readings::{own_axis, Reading, READING_DIAGRAMS, READING_SINGLES};

use super::super::shared::ReproduceError;

/// The friction coefficients the joint study tries: none, the two values around the default
/// that the f study (fig. 1 only) brackets, and the f study's best.
pub const F_GRID: &[f64] = &[0.0, 0.02, DEFAULT_FRICTION, 0.08];

/// Which zeta and beta the figures that leave them to section 4 use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ZetaBeta {
    /// Section 4's physical set (zeta = 0.1342, beta = 0.5), the main report's.
    Section4,
    /// The values of figs. 22-26 (zeta = 0.06, beta = 0.3) for every figure.
    Figs22To26,
}

/// Which damping scale multiplies D^alpha in eq. 12.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// 2 zeta / s, as printed (the main report's).
    Paper,
    /// 2 zeta s^(alpha-2) omega_n^(alpha-1), the consistent transform.
    Dimensional,
}

/// One reading of the paper's unstated inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointReading {
    /// zeta and beta.
    pub zeta_beta: ZetaBeta,
    /// The damping scale.
    pub scale: Scale,
    /// The friction coefficient.
    pub f: f64,
}

impl JointReading {
    /// The main report's reading: section 4's zeta and beta, the paper's scale, the default f.
    pub const DEFAULT: JointReading = JointReading {
        zeta_beta: ZetaBeta::Section4,
        scale: Scale::Paper,
        f: DEFAULT_FRICTION,
    };

    /// Every reading the study tries: zeta and beta x scale x [`F_GRID`], in that order.
    pub fn grid() -> Vec<JointReading> {
        let mut out = Vec::new();
        for zeta_beta in [ZetaBeta::Section4, ZetaBeta::Figs22To26] {
            for scale in [Scale::Paper, Scale::Dimensional] {
                for &f in F_GRID {
                    out.push(JointReading {
                        zeta_beta,
                        scale,
                        f,
                    });
                }
            }
        }
        out
    }

    /// "zeta/beta of sec. 4, scale 2 zeta / s, f = 0.05".
    pub fn label(&self) -> String {
        format!(
            "{}, {}, f = {}",
            match self.zeta_beta {
                ZetaBeta::Section4 => "zeta, beta of sec. 4",
                ZetaBeta::Figs22To26 => "zeta, beta of figs. 22-26",
            },
            match self.scale {
                Scale::Paper => "scale 2 zeta / s",
                Scale::Dimensional => "dimensional scale",
            },
            fmt_x(self.f)
        )
    }

    /// A short name for a spec or a file: "sec4-paper-f0.05".
    pub fn name(&self) -> String {
        format!(
            "{}-{}-f{}",
            match self.zeta_beta {
                ZetaBeta::Section4 => "sec4",
                ZetaBeta::Figs22To26 => "figs22-26",
            },
            match self.scale {
                Scale::Paper => "paper",
                Scale::Dimensional => "dimensional",
            },
            fmt_x(self.f)
        )
    }

    /// The change this reading makes to every point of preset `preset`: f and the scale
    /// always; zeta (and beta, unless the figure sets beta itself) only for the figures that
    /// leave them to section 4 (figs. 22-26 set their own).
    pub fn applier(
        &self,
        preset: &str,
    ) -> Result<impl Fn(&mut PointParams) + Send + Sync + 'static, ReproduceError> {
        let leaves_to_section_4 =
            READING_DIAGRAMS.contains(&preset) || READING_SINGLES.contains(&preset);
        let zeta_beta = match (self.zeta_beta, leaves_to_section_4) {
            (ZetaBeta::Figs22To26, true) => Some((Reading::figs_22_to_26()?, own_axis(preset)?)),
            _ => None,
        };
        let damping = match self.scale {
            Scale::Paper => DampingScale::Paper,
            Scale::Dimensional => DampingScale::Dimensional {
                omega_n: Physical::PAPER.omega_n(),
            },
        };
        let f = self.f;
        Ok(move |p: &mut PointParams| {
            if let Some((reading, own)) = zeta_beta {
                reading.apply(p, own);
            }
            p.model.damping = damping;
            p.model.f = f;
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_reading_changes_no_preset_point() {
        let p = crate::run::single_point("fig6", crate::run::Settings { quick: true }).unwrap();
        let mut q = p;
        (JointReading::DEFAULT.applier("fig6").unwrap())(&mut q);
        assert_eq!(p, q);
        assert_eq!(JointReading::grid().len(), 2 * 2 * F_GRID.len());
        assert!(JointReading::grid().contains(&JointReading::DEFAULT));
    }

    #[test]
    fn figs_22_to_26_keep_their_own_zeta() {
        let r = JointReading {
            zeta_beta: ZetaBeta::Figs22To26,
            scale: Scale::Paper,
            f: 0.0,
        };
        let p = crate::run::single_point("fig23", crate::run::Settings { quick: true }).unwrap();
        let mut q = p;
        (r.applier("fig23").unwrap())(&mut q);
        assert_eq!((q.model.zeta, q.model.f), (p.model.zeta, 0.0));
        let p = crate::run::single_point("fig6", crate::run::Settings { quick: true }).unwrap();
        let mut q = p;
        (r.applier("fig6").unwrap())(&mut q);
        assert_eq!((q.model.zeta, q.model.beta), (0.06, 0.3));
    }
}
