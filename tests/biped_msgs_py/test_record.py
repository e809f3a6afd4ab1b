import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from biped_msgs_py import topics
from biped_msgs_py.bag import bag_file, load_bag
from biped_msgs_py.record import Recorder
from biped_msgs_py.stamps import to_time


def _joint_state(i: int) -> JointState:
    msg = JointState(name=["a", "b"], position=[0.01 * i, -0.01 * i], velocity=[float(i), 0.0], effort=[])
    msg.header.stamp = to_time(0.1 * i)
    return msg


def test_round_trip_in_process(ros, tmp_path):
    probe = ros.node()
    pub_js = probe.create_publisher(JointState, "/joint_states", topics.STATE_QOS)
    pub_odom = probe.create_publisher(Odometry, "/odom", topics.STATE_QOS)
    pub_desc = probe.create_publisher(String, "/robot_description", topics.LATCHED_QOS)
    pub_desc.publish(String(data="<robot/>"))  # before the recorder exists: latched
    rec = ros.add(Recorder(tmp_path / "bag", context=ros.context))
    ros.wait_for(lambda: {"/joint_states", "/odom", "/robot_description"} <= set(rec.subs), what="subscriptions")
    ros.wait_for(lambda: pub_js.get_subscription_count() > 0 and pub_odom.get_subscription_count() > 0)
    n = 50
    for i in range(n):
        pub_js.publish(_joint_state(i))
        odom = Odometry()
        odom.pose.pose.position.x = float(i)
        pub_odom.publish(odom)
        time.sleep(0.002)
    ros.wait_for(lambda: rec.bag.counts["/joint_states"] == n and rec.bag.counts["/odom"] == n,
                 what="all messages recorded")
    rec.bag.close()

    data = load_bag(tmp_path / "bag")
    js = data["/joint_states"]
    assert js.names == ["a", "b"]
    np.testing.assert_allclose(js.fields["position"][:, 0], 0.01 * np.arange(n))
    np.testing.assert_allclose(js.stamp, 0.1 * np.arange(n), atol=1e-9)
    np.testing.assert_array_equal(data["/odom"].fields["pose.pose.position.x"], np.arange(n))
    assert data["/robot_description"].messages[0].data == "<robot/>"

    # rosbag2 layout: profile, encodings, QoS metadata, and payloads a strict CDR reader accepts
    with open(bag_file(tmp_path / "bag"), "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
    for ch in summary.channels.values():
        assert ch.message_encoding == "cdr"
        assert summary.schemas[ch.schema_id].encoding == "ros2msg"
        profiles = yaml.safe_load(ch.metadata["offered_qos_profiles"])
        assert isinstance(profiles, list) and "reliability" in profiles[0]
    with open(bag_file(tmp_path / "bag"), "rb") as f:
        strict = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = [m for _, _, _, m in strict.iter_decoded_messages(topics=["/joint_states"])]
    assert len(decoded) == n and list(decoded[7].position) == pytest.approx([0.07, -0.07])
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap"
    assert meta["message_count"] == 2 * n + 1
    assert meta["relative_file_paths"] == ["bag_0.mcap"]


def test_refuses_existing_output(tmp_path, ros):
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "x").write_text("keep me")
    with pytest.raises(FileExistsError):
        Recorder(tmp_path / "bag", context=ros.context)
    assert (tmp_path / "bag" / "x").read_text() == "keep me"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_executable_closes_cleanly_on_signal(ros, ros_env, tmp_path, sig):
    out = tmp_path / "rec"
    proc = subprocess.Popen([sys.executable, "-m", "biped_msgs_py.record", "-o", str(out), "/joint_states"],
                            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        pub = ros.node().create_publisher(JointState, "/joint_states", topics.STATE_QOS)
        ros.wait_for(lambda: pub.get_subscription_count() > 0, 20.0, "recorder subscription")
        time.sleep(0.5)
        n = 200
        for i in range(n):
            pub.publish(_joint_state(i))
            time.sleep(0.001)
        time.sleep(1.0)  # let the last messages arrive, then stop it mid-run
        proc.send_signal(sig)
        text, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, text
    data = load_bag(out)
    assert data["/joint_states"].log_time.size == n
    assert (out / "metadata.yaml").exists()


def test_write_message_stores_exact_cdr(tmp_path):
    from rclpy.serialization import deserialize_message

    from biped_msgs_py.record import BagWriter

    bag = BagWriter(tmp_path / "b")
    bag.add_topic("/joint_states", "sensor_msgs/msg/JointState", "")
    msg = JointState(name=["l_hip", "l_knee"], position=[0.1, -0.2], velocity=[1.0, 2.0], effort=[])
    msg.header.stamp.sec, msg.header.frame_id = 3, "base_link"
    for k in range(3):
        bag.write_message("/joint_states", msg, (k + 1) * 1_000_000)
    bag.close()
    data = load_bag(tmp_path / "b", ["/joint_states"])["/joint_states"]
    back = data.messages[-1]
    assert list(back.name) == ["l_hip", "l_knee"] and list(back.position) == [0.1, -0.2]
    with open(next((tmp_path / "b").glob("*.mcap")), "rb") as f:
        payloads = [m.data for _, _, m in make_reader(f).iter_messages()]
    assert len(set(payloads)) == 1  # deterministic bytes, no uninitialised padding
    assert deserialize_message(payloads[0], JointState).header.frame_id == "base_link"
    # CDR by hand: encapsulation 4 | stamp 8, frame_id 4+10 -> 22 | names: pad 2, count 4, 4+6, pad 2, 4+7 -> 51 |
    # position: pad 1, count 4, 16 -> 72 | velocity: count 4, pad 4, 16 -> 96 | effort: count 4 -> 100
    assert len(payloads[0]) == 4 + 100
