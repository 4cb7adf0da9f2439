//! Conversions to and from [`nalgebra`] (feature `nalgebra`), for robotics code that keeps its poses
//! as `Isometry2<f64>` and its positions as `Point2<f64>`.
//!
//! A [`Pose`] `(x, y, θ)` is the rigid motion "rotate by `θ`, then translate by `(x, y)`", which is
//! how nalgebra reads an `Isometry2` (`Isometry2::new(Vector2::new(x, y), θ)`): the isometry maps the
//! vehicle's frame (x forward, y to the left) to the world frame. Going back, the heading is the
//! rotation's angle normalised to `[0, 2π)`, as every heading this crate returns; the pose is
//! otherwise unchanged (up to the round-off of one `atan2`).
//!
//! Because Dubins lengths do not change under a rigid motion, a whole query can be moved into a
//! robot's frame with one isometry (`iso * Isometry2::from(q)`), and the answer stays the same.

use nalgebra::{Isometry2, Point2, Vector2};

use crate::Pose;
use crate::pose::normalize_heading;

impl From<Pose> for Isometry2<f64> {
    /// The rigid motion of `pose`: rotation by its heading, then translation to its position.
    ///
    /// ```
    /// use dubins::Pose;
    /// use nalgebra::{Isometry2, Point2};
    /// let iso = Isometry2::from(Pose::new(1.0, 2.0, std::f64::consts::FRAC_PI_2));
    /// // One metre ahead of the vehicle (its x axis) is one metre up the world's y axis.
    /// let ahead = iso * Point2::new(1.0, 0.0);
    /// assert!((ahead - Point2::new(1.0, 3.0)).norm() < 1e-15);
    /// ```
    fn from(pose: Pose) -> Self {
        Isometry2::new(Vector2::new(pose.x, pose.y), pose.heading)
    }
}

impl From<Isometry2<f64>> for Pose {
    /// The pose at the isometry's translation, with its rotation angle as heading (in `[0, 2π)`).
    ///
    /// ```
    /// use dubins::{Pose, shortest_length};
    /// use nalgebra::{Isometry2, Vector2};
    /// let q0 = Pose::new(0.0, 0.0, 0.0);
    /// let q1 = Pose::new(4.0, 1.0, 2.0);
    /// // The same query seen from a robot's frame: the length does not change.
    /// let robot = Isometry2::new(Vector2::new(-3.0, 7.5), -0.4);
    /// let moved = |q: Pose| Pose::from(robot * Isometry2::from(q));
    /// let d = shortest_length(q0, q1, 1.5)?;
    /// assert!((shortest_length(moved(q0), moved(q1), 1.5)? - d).abs() < 1e-12);
    /// assert!((0.0..std::f64::consts::TAU).contains(&moved(q0).heading));
    /// # Ok::<(), dubins::Error>(())
    /// ```
    fn from(iso: Isometry2<f64>) -> Self {
        let t = iso.translation.vector;
        Pose::new(t.x, t.y, normalize_heading(iso.rotation.angle()))
    }
}

impl Pose {
    /// The position of the pose as a point (the heading is dropped).
    ///
    /// ```
    /// use dubins::Pose;
    /// use nalgebra::Point2;
    /// assert_eq!(Pose::new(1.0, -2.0, 3.0).point(), Point2::new(1.0, -2.0));
    /// ```
    #[must_use]
    pub fn point(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }

    /// The pose at `point` with heading `heading` (radians, counter-clockwise from the x axis).
    ///
    /// ```
    /// use dubins::Pose;
    /// use nalgebra::Point2;
    /// let q = Pose::at(Point2::new(5.0, 6.0), 0.5);
    /// assert_eq!(q, Pose::new(5.0, 6.0, 0.5));
    /// assert_eq!(q.point(), Point2::new(5.0, 6.0));
    /// ```
    #[must_use]
    pub fn at(point: Point2<f64>, heading: f64) -> Self {
        Pose::new(point.x, point.y, heading)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DubinsPath, shortest_length};
    use proptest::prelude::*;
    use std::f64::consts::{PI, TAU};

    /// The heading difference reduced to `(-π, π]`, so that `0` and `2π - ε` count as close.
    fn angle_gap(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(TAU);
        d.min(TAU - d)
    }

    #[test]
    fn the_axes_come_out_right() {
        // Heading π: the vehicle's forward axis is the world's -x, its left the world's -y.
        let iso = Isometry2::from(Pose::new(2.0, 0.0, PI));
        assert!((iso * Point2::new(1.0, 0.0) - Point2::new(1.0, 0.0)).norm() < 1e-15);
        assert!((iso * Point2::new(0.0, 1.0) - Point2::new(2.0, -1.0)).norm() < 1e-15);
        // A negative angle comes back in [0, 2π).
        let q = Pose::from(Isometry2::new(Vector2::new(0.0, 0.0), -PI / 2.0));
        assert!((q.heading - 1.5 * PI).abs() < 1e-15);
        assert_eq!(Pose::from(Isometry2::identity()), Pose::default());
    }

    #[test]
    fn sampled_points_lie_where_the_isometry_puts_them() {
        // The point a path reaches, seen through the start pose's isometry, is the same point.
        let q0 = Pose::new(1.0, 1.0, 0.3);
        let path = DubinsPath::shortest(q0, Pose::new(-4.0, 2.0, 2.5), 1.0).unwrap();
        let frame = Isometry2::from(q0);
        for q in path.sample(0.5).unwrap() {
            let local = frame.inverse_transform_point(&q.point());
            assert!((frame * local - q.point()).norm() < 1e-12);
        }
    }

    proptest! {
        #[test]
        fn round_trips_keep_the_pose(x in -1e3f64..1e3, y in -1e3f64..1e3, h in -20.0f64..20.0) {
            let q = Pose::new(x, y, h);
            let back = Pose::from(Isometry2::from(q));
            prop_assert_eq!((back.x, back.y), (x, y));
            prop_assert!(angle_gap(back.heading, h) < 1e-12, "{} vs {}", back.heading, h);
            prop_assert!((0.0..TAU).contains(&back.heading));
            prop_assert_eq!(Pose::at(q.point(), h), q);
        }

        #[test]
        fn lengths_do_not_change_under_a_rigid_motion(
            p in prop::array::uniform3(-50.0f64..50.0),
            g in prop::array::uniform3(-50.0f64..50.0),
            m in prop::array::uniform3(-50.0f64..50.0),
            rho in 0.5f64..5.0,
        ) {
            let (q0, q1) = (Pose::new(p[0], p[1], p[2]), Pose::new(g[0], g[1], g[2]));
            let motion = Isometry2::new(Vector2::new(m[0], m[1]), m[2]);
            let moved = |q: Pose| Pose::from(motion * Isometry2::from(q));
            let d = shortest_length(q0, q1, rho).unwrap();
            let e = shortest_length(moved(q0), moved(q1), rho).unwrap();
            prop_assert!((d - e).abs() <= 1e-9 * (1.0 + d), "{} vs {}", d, e);
        }
    }
}
