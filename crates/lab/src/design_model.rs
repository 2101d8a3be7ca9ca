//! The model a scene's controller is designed on (eq. 9-14), apart from the plant it runs on.
//!
//! The paper designs every controller once, on the nominal model of §2 (d, L_x, L_y, g), and
//! runs those gains on the rig whatever the rig's true geometry is. So does a scene: its
//! `[model]` defaults to the paper's nominal model, and the plant's keys (`plant.linkage`, the
//! panel's scale, …) change what the twin does without touching the gains. A plant that
//! differs from `[model]` is a model mismatch; a scene that wants its controller redesigned
//! for another linkage states the same numbers in both tables.

use crate::check::positive;
use ballplate_design::Geometry;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The design model's geometry (eq. 11-14): what the offline design computes C_x, C_y from.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DesignModel {
    /// Servo arm length d the design assumes [m]. Default 0.024 (§2, below eq. 12). From 1 mm
    /// to 0.2 m: a hobby servo's horn.
    #[schemars(extend("x-unit" = "m", "minimum" = 0.001, "maximum" = 0.2))]
    pub arm_m: f64,
    /// Rod attachment distance L_x the design assumes [m]; more than `arm_m`, at most 2 m.
    /// Default 0.165 (§2).
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0, "maximum" = 2))]
    pub rod_x_m: f64,
    /// Rod attachment distance L_y the design assumes [m]; more than `arm_m`, at most 2 m.
    /// Default 0.135 (§2).
    #[schemars(extend("x-unit" = "m", "exclusiveMinimum" = 0, "maximum" = 2))]
    pub rod_y_m: f64,
    /// Gravitational acceleration the design assumes [m/s²]. Default 9.80665 (standard
    /// gravity, which gives the paper's C_x, C_y). From 0.1 to 100.
    #[schemars(extend("x-unit" = "m/s²", "minimum" = 0.1, "maximum" = 100))]
    pub gravity_m_s2: f64,
}

impl Default for DesignModel {
    fn default() -> Self {
        let g = Geometry::PAPER;
        Self {
            arm_m: g.d,
            rod_x_m: g.l_x,
            rod_y_m: g.l_y,
            gravity_m_s2: g.g,
        }
    }
}

impl DesignModel {
    /// The design's geometry.
    pub fn geometry(&self) -> Geometry {
        Geometry {
            d: self.arm_m,
            l_x: self.rod_x_m,
            l_y: self.rod_y_m,
            g: self.gravity_m_s2,
        }
    }

    /// Every length and g within its range, the arm shorter than either rod (eq. 11-12:
    /// sin ϕ · d / L must stay a sine). Errors name the scene key.
    pub fn validate(&self) -> Result<(), String> {
        within(self.arm_m, "model.arm_m", 0.001, 0.2)?;
        positive(self.rod_x_m, "model.rod_x_m")?;
        positive(self.rod_y_m, "model.rod_y_m")?;
        within(self.rod_x_m, "model.rod_x_m", 0.0, 2.0)?;
        within(self.rod_y_m, "model.rod_y_m", 0.0, 2.0)?;
        within(self.gravity_m_s2, "model.gravity_m_s2", 0.1, 100.0)?;
        for (key, rod) in [
            ("model.rod_x_m", self.rod_x_m),
            ("model.rod_y_m", self.rod_y_m),
        ] {
            if self.arm_m >= rod {
                return Err(format!(
                    "model.arm_m must be less than {key} ({rod}), got {}",
                    self.arm_m
                ));
            }
        }
        Ok(())
    }
}

fn within(v: f64, key: &str, min: f64, max: f64) -> Result<(), String> {
    if (min..=max).contains(&v) {
        Ok(())
    } else {
        Err(format!("{key} must be between {min} and {max}, got {v}"))
    }
}
