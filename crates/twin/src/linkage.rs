//! The servo-arm / rod linkage and the cross joint (eq. 11-12), exact, not small-angle.
//!
//! A servo arm of length d turning by ϕ lifts its rod end by d·sin ϕ; the rod moves the plate
//! point at L from the cross joint by the same height, so sin Φ = (d/L_x) sin ϕ (eq. 11) and
//! sin Θ = (d/L_y) sin θ (eq. 12).
//!
//! The cross joint is two successive rotations about its centre (the plate frame's origin, on
//! the plate's top surface): first the outer axis, the world y axis, by Φ; then the inner
//! axis, the plate's own x axis after that first turn, by −Θ:
//! `R = R_y(Φ) · R_x(−Θ)`. The signs make positive angles accelerate the ball toward +x and
//! +y (eq. 13-14): in the plate frame gravity's tangential part is
//! `g (sin Φ, cos Φ sin Θ)`, so ẍ = (5/7) g sin Φ exactly (eq. 9) and ÿ = (5/7) g sin Θ cos Φ —
//! eq. 10 up to the cross joint's cos Φ (≥ 0.9988 within the ±20° arm limits).

use crate::params::LinkageParams;
use rapier3d::math::glamx::{DQuat, DVec3};

/// Plate tilts [Φ, Θ] [rad] for servo arm angles [ϕ, θ] [rad] (eq. 11-12).
pub fn plate_tilt(linkage: &LinkageParams, servo: [f64; 2]) -> [f64; 2] {
    let sx = (linkage.arm_m / linkage.rod_x_m * servo[0].sin()).clamp(-1.0, 1.0);
    let sy = (linkage.arm_m / linkage.rod_y_m * servo[1].sin()).clamp(-1.0, 1.0);
    [sx.asin(), sy.asin()]
}

/// Servo arm angles that produce the plate tilts (inverse of [`plate_tilt`]); `None` when a
/// tilt is beyond what the arm can reach (|sin Φ| > d/L).
pub fn servo_for_tilt(linkage: &LinkageParams, tilt: [f64; 2]) -> Option<[f64; 2]> {
    let sx = linkage.rod_x_m / linkage.arm_m * tilt[0].sin();
    let sy = linkage.rod_y_m / linkage.arm_m * tilt[1].sin();
    if sx.abs() > 1.0 || sy.abs() > 1.0 {
        return None;
    }
    Some([sx.asin(), sy.asin()])
}

/// Orientation of the plate for tilts [Φ, Θ]: `R_y(Φ) · R_x(−Θ)` (see the module doc).
pub fn plate_rotation(tilt: [f64; 2]) -> DQuat {
    DQuat::from_rotation_y(tilt[0]) * DQuat::from_rotation_x(-tilt[1])
}

/// Unit normal of the plate's top surface in the world for tilts [Φ, Θ].
pub fn plate_normal(tilt: [f64; 2]) -> DVec3 {
    plate_rotation(tilt) * DVec3::Z
}
