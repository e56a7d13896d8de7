# Safe-stop status of the rhothetaphi simulator, published on /simulator/status whenever it
# changes (reliable, transient local: a late subscriber gets the history of the run).

# Simulation time at which the change took effect.
std_msgs/Header header

# True while the plant's brake holds the joints (no valid command for command_timeout with
# command_timeout_action "brake", or from the start or a reset until the first valid command
# with brake_until_commanded); false once commands resume.
bool braked

# What happened: "brake" (engaged on command_timeout), "fault" (a step that would not be
# finite, or a singular A(q), was refused: braked too), "release" (a valid command arrived),
# "zero_effort" or "hold_last" (the timeout action when it is not the brake), "resume"
# (commands came back after one of those), "reset", "awaiting_command" (braked from the start
# or a reset until the first valid command: brake_until_commanded; the next "release" ends it),
# "multiple_commanders" (more than one node publishes commands: every command refused; realtime
# brakes on command_timeout, lockstep takes no step and says "resume" once one remains).
string event
