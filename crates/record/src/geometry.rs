//! What the recorder needs to know about a run besides its trace, and the kinematics that turn
//! the trace's angles into the 3D picture (plate pose, servo arms and rods).
//!
//! Plate frame: origin at the panel centre on the plate's top surface, x and y along the
//! panel's edges (the paper's X and Y axes), z along the plate's normal. World frame: z up;
//! at zero tilt the two frames are parallel.

/// Where a run came from, shown in the recording's properties.
#[derive(Clone, Debug, PartialEq)]
pub struct RunMeta {
    /// Scene name (e.g. `fig05_mpc3`).
    pub scene_name: String,
    /// Controller preset or description (e.g. `mpc3`).
    pub controller: String,
    /// Seed of the run's random generators.
    pub seed: u64,
    /// The scene as run, every default spelled out and overrides applied (TOML), so a
    /// recording says on its own what produced it.
    pub scene_toml: String,
    /// Plant geometry for the 3D view.
    pub geometry: Geometry,
}

/// Plant geometry, m. Defaults are the paper's lab (§2, §4.1) where the paper gives a number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Plate (touch panel) size [x, y]: 322 mm × 247 mm (§4.1).
    pub plate_size_m: [f64; 2],
    /// Plate thickness. Not in the paper; only drawn.
    pub plate_thickness_m: f64,
    /// Ball radius.
    pub ball_radius_m: f64,
    /// Servo arm length d = 0.024 m (eq. 11-12).
    pub arm_length_m: f64,
    /// Distance from the cross joint to the rod attachment [L_x, L_y] = [0.165, 0.135] m.
    pub rod_attach_m: [f64; 2],
    /// World position of the cross joint's centre, where its two axes cross.
    pub pivot_world_m: [f64; 3],
    /// Depth of the cross joint's centre below the plate's top surface, along the normal.
    /// With 0 the plate turns about the panel centre itself.
    pub pivot_below_surface_m: f64,
}

impl Default for Geometry {
    fn default() -> Self {
        Self {
            plate_size_m: [0.322, 0.247],
            plate_thickness_m: 0.005,
            ball_radius_m: 0.015,
            arm_length_m: 0.024,
            rod_attach_m: [0.165, 0.135],
            pivot_world_m: [0.0; 3],
            pivot_below_surface_m: 0.0,
        }
    }
}

/// Length of the drawn push rods between the servo-arm tips and the plate, m. The paper does
/// not give it; it only sets how far below the plate the servos are drawn.
pub const ROD_LENGTH_M: f64 = 0.06;

/// Quaternion [x, y, z, w] of the plate for the tilt [Φ, Θ], rad.
///
/// The cross joint is modelled as an outer axis along world y turned by Φ and an inner axis
/// along the plate's x turned by −Θ: R = R_y(Φ) · R_x(−Θ). The signs follow eq. 9-10:
/// positive Φ lowers the +x edge (the ball rolls to +x), positive Θ lowers the +y edge (the ball
/// rolls to +y). Which axis is outer changes the pose only to second order in the angles.
pub fn plate_rotation(tilt: [f64; 2]) -> [f64; 4] {
    let [phi, theta] = tilt;
    let qy = [0.0, (phi / 2.0).sin(), 0.0, (phi / 2.0).cos()];
    let qx = [(-theta / 2.0).sin(), 0.0, 0.0, (-theta / 2.0).cos()];
    quat_mul(qy, qx)
}

/// Hamilton product a ⊗ b of quaternions [x, y, z, w].
pub fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Rotates v by the unit quaternion q = [x, y, z, w].
pub fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [qx, qy, qz, qw] = q;
    // v + 2w (u × v) + 2 u × (u × v), u = (qx, qy, qz)
    let u = [qx, qy, qz];
    let t = scale(cross(u, v), 2.0);
    add(add(v, scale(t, qw)), cross(u, t))
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

impl Geometry {
    /// World position of a point given in the plate frame, for the plate rotation `q`.
    pub fn plate_to_world(&self, q: [f64; 4], p: [f64; 3]) -> [f64; 3] {
        let about_pivot = [p[0], p[1], p[2] + self.pivot_below_surface_m];
        add(self.pivot_world_m, rotate(q, about_pivot))
    }

    /// World position of the plate's centre (middle of its thickness), for the box.
    pub fn plate_center_world(&self, q: [f64; 4]) -> [f64; 3] {
        self.plate_to_world(q, [0.0, 0.0, -self.plate_thickness_m / 2.0])
    }

    /// Servo-arm and rod of axis `axis` (0 = x, 1 = y) as a 3-point polyline in world
    /// coordinates: servo shaft, arm tip, rod attachment under the plate.
    ///
    /// The servos sit fixed below the plate's +x and +y edges; at zero arm angle the arm points
    /// outwards and the rod hangs straight down. A positive arm angle lowers the arm tip, and
    /// with it the rod and that edge of the plate, so the arm's height change d·sin ϕ equals the
    /// attachment's L·sin Φ as in eq. 11-12.
    pub fn servo_linkage(&self, axis: usize, arm_angle: f64, q: [f64; 4]) -> [[f64; 3]; 3] {
        let l = self.rod_attach_m[axis];
        let d = self.arm_length_m;
        let mut along = [0.0; 3];
        along[axis] = 1.0;
        let attach_plate = add(scale(along, l), [0.0, 0.0, -self.plate_thickness_m]);
        // Shaft where the untilted attachment is: (L − d) out, a rod length lower.
        let rest_attach = self.plate_to_world([0.0, 0.0, 0.0, 1.0], attach_plate);
        let shaft = add(
            add(rest_attach, scale(along, -d)),
            [0.0, 0.0, -ROD_LENGTH_M],
        );
        let tip = add(
            add(shaft, scale(along, d * arm_angle.cos())),
            [0.0, 0.0, -d * arm_angle.sin()],
        );
        [shaft, tip, self.plate_to_world(q, attach_plate)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn positive_phi_lowers_the_plus_x_edge() {
        let g = Geometry::default();
        let q = plate_rotation([0.05, 0.0]);
        let edge = g.plate_to_world(q, [0.1, 0.0, 0.0]);
        assert!(edge[2] < 0.0);
        assert!(close(edge[2], -0.1 * 0.05f64.sin()));
        // No roll about x from Φ alone.
        assert!(close(g.plate_to_world(q, [0.0, 0.1, 0.0])[2], 0.0));
    }

    #[test]
    fn positive_theta_lowers_the_plus_y_edge() {
        let g = Geometry::default();
        let q = plate_rotation([0.0, 0.05]);
        let edge = g.plate_to_world(q, [0.0, 0.1, 0.0]);
        assert!(close(edge[2], -0.1 * 0.05f64.sin()));
        assert!(close(g.plate_to_world(q, [0.1, 0.0, 0.0])[2], 0.0));
    }

    #[test]
    fn rotation_is_unit_and_zero_tilt_is_identity() {
        let q = plate_rotation([0.3, -0.2]);
        let n: f64 = q.iter().map(|c| c * c).sum();
        assert!(close(n, 1.0));
        assert_eq!(plate_rotation([0.0, 0.0]), [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn rod_tip_follows_the_plate_to_first_order() {
        // With sin Φ = (d/L) sin ϕ the arm tip and the attachment drop by the same height.
        let g = Geometry::default();
        let arm = 0.2_f64;
        let phi = (g.arm_length_m / g.rod_attach_m[0] * arm.sin()).asin();
        let q = plate_rotation([phi, 0.0]);
        let [shaft, tip, attach] = g.servo_linkage(0, arm, q);
        let rest = g.servo_linkage(0, 0.0, plate_rotation([0.0, 0.0]));
        assert_eq!(shaft, rest[0]);
        let tip_drop = rest[1][2] - tip[2];
        let attach_drop = rest[2][2] - attach[2];
        assert!((tip_drop - attach_drop).abs() < 1e-3 * tip_drop.abs() + 2e-4);
        assert!(tip_drop > 0.0);
    }
}
