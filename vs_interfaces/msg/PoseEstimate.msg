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
