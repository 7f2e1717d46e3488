//! The rapier2d world seen from above (no gravity): the walls, supports and large rocks as fixed
//! colliders and the rover as a velocity-driven dynamic body; contacts are counted as collisions.

use hal::Pose2;
use rapier2d::prelude::*;

use crate::config::SimConfig;
use crate::error::SimError;
use crate::geom::{self, P2};
use crate::world::Obstacle;

/// Shapes closer than this count as touching, metres. Contact is tested on the exact geometry
/// after each step rather than on rapier's contact manifolds, whose distances are those of the
/// narrow phase before the solver moved the bodies (and include speculative contacts).
const TOUCH_M: f64 = 1e-3;

/// Axis-aligned bounds `(min_x, min_y, max_x, max_y)`, metres.
type Bounds = (f64, f64, f64, f64);

pub(crate) struct Physics {
    world: PhysicsWorld,
    rover: RigidBodyHandle,
    half_extents: (f64, f64),
    /// Obstacle outlines with their bounds `(min_x, min_y, max_x, max_y)`.
    obstacles: Vec<(Bounds, Vec<P2>)>,
    in_contact: bool,
    collisions: usize,
    contact_steps: u64,
    steps: u64,
}

impl Physics {
    pub(crate) fn new(
        config: &SimConfig,
        obstacles: &[Obstacle],
        pose: Pose2,
    ) -> Result<Self, SimError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = config.physics.dt_s as Real;
        for (i, o) in obstacles.iter().enumerate() {
            let points: Vec<Vector> = o
                .outline_m
                .iter()
                .map(|p| Vector::new(p.0 as Real, p.1 as Real))
                .collect();
            let collider = ColliderBuilder::convex_polyline(points)
                .ok_or_else(|| SimError::Layout(format!("obstacle {i} is not a convex polygon")))?;
            world.insert_collider(collider.friction(0.5), None);
        }
        let body = RigidBodyBuilder::dynamic()
            .pose(rapier_pose(pose))
            .can_sleep(false)
            .linear_damping(0.0)
            .angular_damping(0.0);
        let collider = ColliderBuilder::cuboid(
            (config.rover.length_m / 2.0) as Real,
            (config.rover.width_m / 2.0) as Real,
        )
        .density(200.0)
        .friction(0.5)
        .restitution(0.0);
        let (rover, _) = world.insert(body, collider);
        Ok(Self {
            world,
            rover,
            half_extents: (config.rover.length_m / 2.0, config.rover.width_m / 2.0),
            obstacles: obstacles
                .iter()
                .map(|o| (geom::bounds(&o.outline_m), o.outline_m.clone()))
                .collect(),
            in_contact: false,
            collisions: 0,
            contact_steps: 0,
            steps: 0,
        })
    }

    /// Moves the rover (at rest) to a pose.
    pub(crate) fn teleport(&mut self, pose: Pose2) {
        if let Some(body) = self.world.bodies.get_mut(self.rover) {
            body.set_position(rapier_pose(pose), true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(0.0, true);
        }
        self.in_contact = false;
    }

    /// The rover's true pose.
    pub(crate) fn pose(&self) -> Pose2 {
        match self.world.bodies.get(self.rover) {
            Some(body) => {
                let t = body.translation();
                Pose2::new(
                    f64::from(t.x),
                    f64::from(t.y),
                    f64::from(body.rotation().angle()),
                )
            }
            None => Pose2::default(),
        }
    }

    /// One physics step with the rover driven at a world-frame velocity and yaw rate.
    pub(crate) fn step(&mut self, vx_world_mps: f64, vy_world_mps: f64, wz_radps: f64) {
        if let Some(body) = self.world.bodies.get_mut(self.rover) {
            body.set_linvel(
                Vector::new(vx_world_mps as Real, vy_world_mps as Real),
                true,
            );
            body.set_angvel(wz_radps as Real, true);
        }
        self.world.step();
        self.steps += 1;
        let touching = self.touching();
        if touching {
            self.contact_steps += 1;
            if !self.in_contact {
                self.collisions += 1;
                tracing::warn!(pose = ?self.pose(), "rover touched an obstacle");
            }
        }
        self.in_contact = touching;
    }

    /// Whether the rover's body touches (or overlaps) an obstacle now.
    fn touching(&self) -> bool {
        let pose = self.pose();
        let body = geom::rectangle(
            (pose.x_m, pose.y_m),
            self.half_extents.0,
            self.half_extents.1,
            pose.theta_rad,
        );
        let (x0, y0, x1, y1) = geom::bounds(&body);
        self.obstacles.iter().any(|((a, b, c, d), outline)| {
            *c >= x0 - TOUCH_M
                && *a <= x1 + TOUCH_M
                && *d >= y0 - TOUCH_M
                && *b <= y1 + TOUCH_M
                && geom::polygon_distance(outline, &body) <= TOUCH_M
        })
    }

    pub(crate) fn collisions(&self) -> usize {
        self.collisions
    }

    pub(crate) fn contact_steps(&self) -> u64 {
        self.contact_steps
    }

    pub(crate) fn steps(&self) -> u64 {
        self.steps
    }
}

fn rapier_pose(pose: Pose2) -> Pose {
    Pose::new(
        Vector::new(pose.x_m as Real, pose.y_m as Real),
        pose.theta_rad as Real,
    )
}
