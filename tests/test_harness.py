"""The test harness itself: its executor keeps spinning whatever a test does from its own thread."""

from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int32


def test_subscriptions_destroyed_from_the_test_thread_do_not_stop_the_executor(ros):
    # a publisher at 2 kHz and a subscription made, fed and destroyed over and over from this thread: a destroy
    # that lands while the executor builds its wait set used to end the executor's thread (InvalidHandle)
    source = ros.node("source")
    pub = source.create_publisher(Int32, "harness_ticks", 10)
    sent = [0]

    def tick() -> None:
        sent[0] += 1
        pub.publish(Int32(data=sent[0]))
    source.create_timer(0.0005, tick)
    probe = ros.node()
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
    for _ in range(1000):
        got: list[Int32] = []
        sub = probe.create_subscription(Int32, "harness_ticks", got.append, qos)
        ros.wait_for(lambda got=got: got, what="a message on the new subscription")
        probe.destroy_subscription(sub)
    before = sent[0]
    ros.wait_for(lambda: sent[0] > before + 10, what="the timer still firing")
    assert ros.error is None
