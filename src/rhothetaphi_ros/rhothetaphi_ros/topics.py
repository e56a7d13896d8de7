"""The topic names of the suite, in one place (ROS-free).

The simulator publishes the joint states and the clock and subscribes to the effort commands
(ros2_control's JointGroupEffortController convention); the controller answers every joint
state with a command.  Each node publishes its own diagnostics under its private namespace
(``~/state``, ``~/status``: they follow a renamed node); with the default node names they are
the absolute names below, which the demo, the recorder and the plot use.
"""

#: sensor_msgs/JointState, simulator -> controller (stamped with simulation time).
JOINT_STATE_TOPIC = "/joint_states"
#: rosgraph_msgs/Clock, simulator -> everyone with use_sim_time.
CLOCK_TOPIC = "/clock"
#: std_msgs/Float64MultiArray, controller -> simulator (description joint order, answer tag).
COMMAND_TOPIC = "/effort_controller/commands"

#: rhothetaphi_msgs/ControllerState, the controller's ~/state.
CONTROLLER_STATE_PRIVATE = "~/state"
CONTROLLER_STATE_TOPIC = "/controller/state"
#: rhothetaphi_msgs/SimulatorStatus (transient local), the simulator's ~/status.
SIMULATOR_STATUS_PRIVATE = "~/status"
SIMULATOR_STATUS_TOPIC = "/simulator/status"
