"""What makes `make test` the fast loop: the test-run discovery wait and the heavy cases.

TEST_DISCOVERY_WAIT: the nodes' watch for another node of their name
(rhothetaphi_ros.ros_parameters.refuse_duplicate_node, 1 s by default, for users) costs every
node start 1 s.  A test run's domain is private: conftest.py reserves it with a lock no other
test run, demo or benchmark of this machine can take (rhothetaphi_ros.ros_domain, one per
process, so one per pytest-xdist worker) and discovery stays on localhost, so no node of
anyone else can be on it.  conftest.py exports RHOTHETAPHI_DISCOVERY_WAIT=0 to every process
the tests start (an exported value is kept); the tests of the check itself give it 5 s
(test/integration/test_duplicate_nodes.py, test/demo/test_demo_concurrency.py).

HEAVY: the long ROS integration cases `make test` leaves to `make test-all` (CI runs both):
each takes 10-30 s on 2 cores and repeats, longer or on one more path, what a faster test of
`make test` covers (the reason beside each).  Listed here, not marked in the test files, so a
test renamed or moved falls back into `make test`, never out of both;
test/workspace/test_fast_loop.py checks that every entry names a test that exists.
"""

TEST_DISCOVERY_WAIT = "0"

#: The test files whose nodes run their loops at SCHED_FIFO (50, the recorder and demo 40) for
#: seconds: lockstep pairs as fast as their messages go (up to a core), realtime pairs at
#: 0.5-2 kHz.  Two such tests on two xdist workers could take both cores from everything of
#: normal priority (the test processes reading the nodes' output among them), so they form one
#: xdist group (`--dist loadgroup`): one worker runs them one at a time, as before, while the
#: other runs the rest.  Beside the folders, the files elsewhere that start such processes:
#: test_watch.py (a realtime composed run at SCHED_FIFO 50 for its whole module: on the other
#: worker it made test_intruders.py's realtime pair miss 165 ticks, and the group's loops in
#: turn delayed watch's discovery past its reading), test_sigint_in_scripts.py (a realtime
#: simulator and a composed run through rtp_run), the recorder tests (the recorder at
#: SCHED_FIFO 40 under a publisher's burst).  A file is grouped when it starts a process that
#: may run at SCHED_FIFO; a test that only starts a node that refuses its start (exit 2) or a
#: node of normal scheduling stays out (test/workspace/test_fast_loop.py checks the paths).
SCHED_FIFO_GROUP = "sched_fifo_loops"
SCHED_FIFO_PATHS = (
    "test/integration/",
    "test/demo/",
    "test/load/",
    "test/nodes/test_watch.py",
    "test/nodes/test_sigint_in_scripts.py",
    "test/bag/test_recorder.py",
    "test/bag/test_recorder_sigkill.py",
)


def xdist_group(nodeid: str) -> str | None:
    """The xdist group of a test: SCHED_FIFO_GROUP for the files above, else none."""
    return SCHED_FIFO_GROUP if nodeid.startswith(SCHED_FIFO_PATHS) else None


_LOCKSTEP = "test/integration/test_lockstep.py::"
_COMPOSED = "test/integration/test_composed.py::"
_SIGKILL = "test/bag/test_recorder_sigkill.py::"
_PANDA = "test/demo/test_demo_panda.py::"
_DEMO_ARGUMENTS = "test/demo/test_demo_arguments.py::"
_ISOLATION = "test/workspace/test_package_isolation.py::"

#: pytest node id (without parameters: every case) -> why `make test` can do without it.
HEAVY: dict[str, str] = {
    _LOCKSTEP + "test_converges_retargets_live_and_rejects_bad_values": (
        "30 s (issue 19); a lockstep run that re-targets live: test/demo/test_demo.py's lockstep "
        "demo; alpha1 = -0.699: test/control; the controller's refusals over ROS: "
        "test_composed.py's realtime test and test/control/test_parameters.py"
    ),
    _COMPOSED + "test_composed_lockstep_under_a_flood_of_rejected_commands": (
        "27 s; the same flood against two processes stays: test_lockstep.py's flood test"
    ),
    _SIGKILL + "test_sigkilled_recorder_loses_at_most_the_last_second[sqlite3]": (
        "17 s; the same SIGKILL and reindex of an MCAP bag stays (the [mcap] case)"
    ),
    _PANDA + "test_panda_demo_writes_bag_summary_and_plot_and_approaches_both_poses": (
        "16 s of set-up (a Panda demo); the demo pipeline: test/demo/test_demo.py; the Panda "
        "files offline: test_the_offline_command_runs_the_panda_files"
    ),
    _PANDA + "test_panda_lockstep_run_matches_the_offline_loop_on_the_same_files": (
        "the same Panda demo run; lockstep == offline: test/integration/test_lockstep.py"
    ),
    _DEMO_ARGUMENTS + "test_lockstep_demo_at_250_hz_retargets_and_ends": (
        "a second lockstep demo at another rate; the 500 Hz one stays: test/demo/test_demo.py"
    ),
    "test/control/test_reach.py::test_ten_random_full_poses_are_reached_in_10_s": (
        "86-113 s on a loaded machine (20 closed-loop runs); reaching random poses: "
        "test/study/test_reach_core.py's generated-arm poses and test_reach.py's near-stop, "
        "near-singular and unreachable targets; the 10 + 10 seeded poses of issue 16 in test-all"
    ),
    _ISOLATION + "test_a_package_built_alone_installs_its_files": (
        "colcon builds each package alone (89 s of set-up each, loaded); every make build "
        "installs them together, test_shipped_files_are_in_the_source_packages checks the files"
    ),
    _ISOLATION + "test_the_installed_model_finds_its_robot_description": (
        "the same isolated builds; the installed model's files: every test of the built workspace"
    ),
    _ISOLATION + "test_the_installed_description_finds_its_files": (
        "the same isolated builds; the installed description's files: test/description"
    ),
    _COMPOSED
    + "test_composed_lockstep_is_bit_identical_to_two_processes_and_to_the_offline_loop": (
        "53 s loaded; lockstep == offline: test_lockstep.py's identity test; the composed "
        "process: test_composed.py's realtime test"
    ),
    "test/integration/test_two_hosts.py::"
    "test_realtime_across_two_hosts_converges_retargets_and_brakes_on_a_pulled_cable": (
        "49 s loaded; two hosts: the lockstep two-host test stays; the brake on lost commands: "
        "test_realtime.py"
    ),
    "test/study/test_study_dask_cluster.py::"
    "test_cluster_study_equals_serial_and_survives_a_killed_worker[two-hosts]": (
        "the same cluster test on one host stays ([loopback])"
    ),
    "test/study/test_study_dask_cluster.py::"
    "test_killed_study_process_resumes_without_recomputing": (
        "43 s loaded; resuming: test_study_runner.py's "
        "test_a_failed_study_resumes_without_recomputing"
    ),
}
