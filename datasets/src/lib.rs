//! Mission records: recording every run to MCAP files with the ROS 2 profile, replaying recorded
//! runs through the executive's perception and belief update, and evaluating recorded image
//! datasets offline.
