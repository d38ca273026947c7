# Estimated pose of the 3-D marker seen from the hand/camera frame, c_T_m (one per stereo frame pair).
# header.stamp is the stamp of the stereo pair this estimate was computed from;
# header.frame_id is the camera (hand) frame Sigma_C.
std_msgs/Header header

# c_T_m: pose of Sigma_M expressed in Sigma_C (position in metres, unit quaternion).
geometry_msgs/Pose pose

# Best fitness of this generation (Eq. 14 averages it over time); about 0.9 for a correct match.
float64 fitness

# Index of the GA generation (one generation per frame pair: "1-Step GA").
uint32 generation

# True when the estimate may be used for control (fitness above the node's threshold).
bool valid

# True when motion feed-forward (Eq. 1-3) shifted the population before this generation.
bool mff_applied

# Wall-clock time spent on this frame pair inside the recogniser [s].
float64 processing_time

# Frame pairs that arrived while busy and were dropped before this one (newest-wins policy).
uint32 dropped_frames

# Which estimator produced it: "ga" (1-Step GA) or "baseline" (colour segmentation + triangulation).
string estimator

# Beyond the paper: the marker's own twist in Sigma_W at header.stamp, [w_r_dot_m; w_omega_m] (linear
# velocity of Sigma_M's origin [m/s], angular velocity [rad/s]), from the recogniser's constant-velocity
# Kalman filter of w_T_c(q_k) * c_T_m (vs_recognition/target_motion.py). In this message, not on a topic of
# its own, so that it is stamped and delivered with the estimate it belongs to (one message per frame:
# lockstep runs stay deterministic). Use it only when target_twist_valid (the filter has converged).
bool target_twist_valid
geometry_msgs/Twist target_twist
# Row-major 6x6 covariance of [linear; angular] (zeros before the filter's first update).
float64[36] target_twist_covariance

# True when the MFF shift also applied the J_N term of Eq. (1) with target_twist (mff: hand_target).
bool mff_target_applied
