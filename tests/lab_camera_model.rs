//! The mission's default camera model is the lab's default camera: the whole rocks perception
//! reports per frame, on a lab the model was not measured on, are those the planner expects
//! (`docs/decisions/0013-the-arm-cameras-footprint.md`). A camera whose footprint changes without
//! the model being measured again fails here: the 640 x 480 camera held 2.66 whole rocks a
//! frame and the 960 x 720 one 6.55 (decision 0013), against the model's 4.46.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use autonomy::mission::MissionConfig;
use marslab::{trial_seed, LabMission};
use planning::PlanRng;
use rand::SeedableRng;
use simrover::SimConfig;

#[test]
fn the_default_camera_model_expects_the_whole_rocks_the_default_camera_delivers() {
    let mission = MissionConfig::default();
    let expected = mission
        .camera_model
        .detected_rocks_per_frame
        .expect("the default camera model gives its rocks per frame");
    let LabMission { lab, setup, .. } =
        LabMission::prepare(&mission, &SimConfig::default(), 4, trial_seed(4, 0)).unwrap();
    let mut rng = PlanRng::seed_from_u64(4);
    let frames = 24;
    let mut whole = 0;
    for _ in 0..frames {
        let pose = lab
            .sample_free_pose(&mut rng, setup.safety.clearance_m)
            .unwrap();
        let (frame, _) = lab.render_view(pose, false).unwrap();
        let seg = setup.segmenter.detect(&frame, &setup.camera).unwrap();
        whole += seg.rocks.iter().filter(|r| !r.touches_border).count();
    }
    let measured = whole as f64 / f64::from(frames);
    assert!(
        (measured - expected).abs() <= 0.25 * expected,
        "{measured:.2} whole rocks per frame over {frames} frames of lab 4, the camera model \
         expects {expected:.2}: measure it again (`continuum sim labelled-set`, `continuum \
         perceive eval`)"
    );
}
