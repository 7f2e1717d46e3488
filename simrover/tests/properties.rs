//! Properties over arbitrary input: any commands keep the rover inside the walls, any view
//! renders a well-formed frame, no input panics.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop)]

use std::cell::RefCell;

use hal::{Clock, OmniDrive, Pose2, Twist2};
use proptest::prelude::*;
use simrover::{MarsLab, SimConfig};

thread_local! {
    static LAB: RefCell<MarsLab> = RefCell::new(MarsLab::new(SimConfig::default(), 77).unwrap());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn any_commands_keep_the_rover_inside_the_walls(
        commands in prop::collection::vec((-2.0f64..2.0, -2.0f64..2.0, -5.0f64..5.0, 0.0f64..2.0), 1..12)
    ) {
        LAB.with(|lab| {
            let mut lab = lab.borrow_mut();
            for (vx, vy, wz, dt) in commands {
                lab.command(Twist2 { vx_mps: vx, vy_mps: vy, wz_radps: wz }).unwrap();
                lab.wait(dt).unwrap();
                let p = lab.true_pose();
                prop_assert!(p.is_finite());
                // The centre stays at least the half-width inside the 0.1 m walls (1 cm slack
                // for contact resolution).
                prop_assert!(p.x_m > 0.1 + 0.25 - 0.01 && p.x_m < 19.9 - 0.25 + 0.01, "{p:?}");
                prop_assert!(p.y_m > 0.1 + 0.25 - 0.01 && p.y_m < 6.9 - 0.25 + 0.01, "{p:?}");
            }
            lab.stop().unwrap();
            Ok(())
        })?;
    }

    #[test]
    fn any_finite_view_renders_a_well_formed_frame(
        x in -5.0f64..25.0, y in -5.0f64..12.0, theta in -10.0f64..10.0, uv in any::<bool>()
    ) {
        LAB.with(|lab| {
            let lab = lab.borrow();
            let (frame, truth) = lab.render_view(Pose2::new(x, y, theta), uv).unwrap();
            prop_assert_eq!(frame.data.len(), 800 * 600 * 3);
            prop_assert_eq!(truth.labels.len(), 800 * 600);
            let counted: usize = truth.location_pixels.iter().sum();
            prop_assert!(counted <= 800 * 600);
            Ok(())
        })?;
    }
}
