//! The simulated Mars Lab: implements the `hal` traits with rigid-body physics, a rendered
//! top-down arm camera, a UV lamp and noisy localisation, so that the whole stack above the HAL
//! runs and is tested without hardware, deterministically from a seed.
