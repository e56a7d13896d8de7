"""GraphWatch (issue 18 item 5), with a stand-in node: a namesake that stays on the graph is
warned about (throttled), one that leaves within its own start-up check is not; a second
publisher of the watched topic is named."""

from rhothetaphi_ros.ros_parameters import (
    GRAPH_CHECK,
    GRAPH_WARNING_PERIOD,
    NAMESAKE_PERSISTS,
    GraphWatch,
)


class Logger:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(text)


class Context:
    def get_domain_id(self):
        return 121


class Info:
    def __init__(self, name):
        self.node_namespace, self.node_name = "/", name


class FakeNode:
    def __init__(self, names, publishers=1):
        self.names = names
        self.publishers = publishers
        self.logger = Logger()
        self.stop_requested = False
        self.context = Context()

    def get_fully_qualified_name(self):
        return "/simulator"

    def get_node_names_and_namespaces(self):
        return self.names

    def get_logger(self):
        return self.logger

    def count_publishers(self, topic):
        return self.publishers

    def get_publishers_info_by_topic(self, topic):
        return [Info("simulator"), Info("fake")][: self.publishers]


TWO = [("simulator", "/"), ("simulator", "/"), ("controller", "/")]
ONE = [("simulator", "/"), ("controller", "/")]


def test_a_namesake_that_stays_is_warned_about_throttled_and_nothing_stops():
    node = FakeNode(TWO)
    watch = GraphWatch(node)
    now = 0.0
    for _ in range(100):  # 50 s of checks
        watch.check(now)
        now += GRAPH_CHECK
    assert not node.stop_requested
    assert 1 <= len(node.logger.lines) <= 50 / GRAPH_WARNING_PERIOD + 1
    assert "a second node named /simulator is on ROS_DOMAIN_ID 121" in node.logger.lines[0]
    assert "param_set refuses them" in node.logger.lines[0]


def test_a_namesake_that_leaves_within_its_start_up_check_is_not_warned_about():
    # the second /simulator of test_duplicate_nodes refuses at start-up and leaves
    node = FakeNode(TWO)
    watch = GraphWatch(node)
    watch.check(1.0)
    node.names = ONE
    watch.check(1.0 + GRAPH_CHECK)
    node.names = TWO
    watch.check(1.0 + 2 * GRAPH_CHECK)  # another one: its own persistence clock
    watch.check(1.0 + 2 * GRAPH_CHECK + NAMESAKE_PERSISTS / 2)
    assert node.logger.lines == []


def test_a_second_publisher_of_the_watched_topic_is_named():
    node = FakeNode(ONE, publishers=2)
    watch = GraphWatch(node, "/joint_states")
    watch.check(1.0)
    (text,) = node.logger.lines
    assert "2 nodes publish on /joint_states (/fake, /simulator)" in text


def test_nothing_to_say_on_a_clean_graph():
    node = FakeNode(ONE)
    watch = GraphWatch(node, "/joint_states")
    for step in range(40):
        watch.check(step * GRAPH_CHECK)
    assert node.logger.lines == [] and not node.stop_requested


# ---- the later of two namesakes stops (NamesakeGuard) -------------------------------------


class Publisher:
    topic_name = "/simulator/_started"

    def __init__(self):
        self.sent = []

    def publish(self, msg):
        self.sent.append(msg)


class GuardedNode(FakeNode):
    """A FakeNode that NamesakeGuard can create its publisher and subscription on."""

    def __init__(self, names, started_publishers=1):
        super().__init__(names)
        self.started_publishers = started_publishers
        self.stops = []
        self.logger.error = self.logger.lines.append

    def create_publisher(self, *args):
        self.publisher = Publisher()
        return self.publisher

    def create_subscription(self, *args):
        return object()

    def count_publishers(self, topic):
        if topic.endswith("/_started"):
            return self.started_publishers + len(self.others)
        return self.publishers

    def get_publishers_info_by_topic(self, topic):
        if topic.endswith("/_started"):
            return [Info(name) for name in (["simulator"] * self.started_publishers + self.others)]
        return super().get_publishers_info_by_topic(topic)

    others: list = []  # names of other nodes publishing on ~/_started

    def stop_process(self, code):
        self.stops.append(code)


def guarded(started_ns, names=TWO, started_publishers=2):
    from rhothetaphi_ros.ros_parameters import NamesakeGuard

    node = GuardedNode(names, started_publishers)
    node.namesake_guard = NamesakeGuard(node, now_ns=started_ns)
    return node


def stamp(ns):
    from builtin_interfaces.msg import Time

    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def test_the_guard_publishes_its_start_and_the_later_namesake_stops_with_exit_2():
    newcomer = guarded(20_000_000_000)
    (own,) = newcomer.publisher.sent
    assert (own.sec, own.nanosec) == (20, 0)
    newcomer.namesake_guard.heard(own)  # its own stamp, heard back: not a namesake
    GraphWatch(newcomer).check(0.0)
    assert newcomer.stops == []
    newcomer.namesake_guard.heard(stamp(7_500_000_000))  # one started 12.5 s before
    GraphWatch(newcomer).check(0.0)
    assert newcomer.stops == [2]
    (text,) = newcomer.logger.lines
    assert "a node /simulator started 12.50 s before this one is running on ROS_DOMAIN_ID" in text
    assert "this one stops (exit 2)" in text


def test_the_earlier_namesake_keeps_running():
    older = guarded(7_500_000_000)
    older.namesake_guard.heard(stamp(20_000_000_000))
    watch = GraphWatch(older)
    for step in range(10):
        watch.check(step * GRAPH_CHECK)
    assert older.stops == [] and not older.stop_requested


def test_an_older_start_heard_from_a_namesake_that_left_is_forgotten():
    node = guarded(20_000_000_000)
    node.namesake_guard.heard(stamp(7_500_000_000), now=100.0)
    node.started_publishers = 1  # the older one left before the graph check
    node.namesake_guard.older_start(now=100.0 + NAMESAKE_PERSISTS)
    node.started_publishers = 2  # a later one arrives
    GraphWatch(node).check(0.0)
    assert node.stops == []


def test_without_run_nodes_the_later_namesake_sets_stop_requested():
    node = guarded(20_000_000_000)
    del GuardedNode.stop_process
    try:
        node.namesake_guard.heard(stamp(1))
        GraphWatch(node).check(0.0)
    finally:
        GuardedNode.stop_process = lambda self, code: self.stops.append(code)
    assert node.stop_requested


def test_an_old_stamp_from_a_node_of_another_name_stops_nothing():
    # an intruder named otherwise publishing a forged start on /simulator/_started
    node = guarded(20_000_000_000, names=ONE, started_publishers=1)
    node.others = ["intruder"]
    node.namesake_guard.heard(stamp(1))
    watch = GraphWatch(node)
    for step in range(10):
        watch.check(step * GRAPH_CHECK)
    assert node.stops == [] and not node.stop_requested


def test_a_flood_of_stamps_costs_one_number():
    node = guarded(20_000_000_000, names=ONE, started_publishers=1)
    node.others = ["intruder"]
    for ns in range(100_000, 0, -1):
        node.namesake_guard.heard(stamp(ns))
    assert node.namesake_guard.oldest == 1
    assert not hasattr(node.namesake_guard, "older")
