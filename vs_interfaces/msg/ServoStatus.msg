# Status of the position-based visual servo controller (Eq. 4-12), one per control cycle.
# header.stamp is the stamp of the frame the command answers.
std_msgs/Header header

uint8 TRACKING=0
uint8 HOLDING_LOST_TARGET=1
uint8 LIMIT=2
uint8 STOPPED=3
uint8 WAITING=4
uint8 state

# Human-readable reason for the state (e.g. which limit, why the target is considered lost).
string message

# Pose error c_T_{C,Cd} = c_T_m * cd_T_m^-1 (Eq. 6): position [m] and quaternion-error vector part.
geometry_msgs/Vector3 position_error
geometry_msgs/Vector3 orientation_error

# Commanded joint velocities q_dot_d [rad/s] (Eq. 12), in the order of joint_names.
string[] joint_names
float64[] q_dot_d

# Condition number of the 6x7 Jacobian and the velocity scale applied by the safety layer (1 = none).
float64 condition_number
float64 velocity_scale
