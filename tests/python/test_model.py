"""Robots (URDF, DH, shipped names), forward kinematics and Jacobians, single and batched."""

import numpy as np
import pytest

import armkit
from conftest import SOURCE


def test_version_and_shipped_robot(robot):
    assert armkit.__version__.count(".") == 2
    assert robot.name == "mega6"
    assert robot.num_positions == 6
    assert len(robot.position_names) == 6
    assert np.all(robot.lower < robot.upper)


def test_urdf_file_and_string_and_dh_give_the_same_chain(robot):
    urdf = SOURCE / "robots/mega6/mega6.urdf"
    from_file = armkit.load_robot(str(urdf))
    from_text = armkit.load_urdf_string(urdf.read_text(), "mega6.urdf", base_dir=str(urdf.parent))
    dh = armkit.load_robot(str(SOURCE / "robots/mega6/mega6.dh.yaml"))
    assert from_file.num_positions == from_text.num_positions == dh.num_positions == 6
    q = np.array([0.3, -0.2, 0.4, 0.1, -0.5, 0.2])
    a = from_file.chain().fk(q)
    b = from_text.chain().fk(q)
    np.testing.assert_allclose(a, b, atol=1e-12)
    text = (SOURCE / "robots/mega6/mega6.dh.yaml").read_text()
    assert armkit.load_dh_string(text, "mega6.dh.yaml").num_positions == 6


def test_bad_urdf_names_the_line():
    with pytest.raises(armkit.ParseError, match=r"bad\.urdf:\d+"):
        armkit.load_urdf_string("<robot name='x'>\n<link name='a'/>\n<joint name='j' type='revolute'>"
                                "</joint></robot>", "bad.urdf")
    with pytest.raises(armkit.FileError):
        armkit.load_robot("/nonexistent/robot.urdf")


def test_fk_single_batch_and_seven_vector_forms(chain):
    rng = np.random.default_rng(1)
    q = rng.uniform(chain.lower, chain.upper, size=(50, chain.dof))
    X = chain.fk_batch(q)
    assert X.shape == (50, 4, 4)
    for i in range(50):
        np.testing.assert_allclose(X[i], chain.fk(q[i]), atol=1e-14)
    seven = armkit.pose_to_xyz_quat(X[3])
    assert seven.shape == (7,)
    # A pose given as [x, y, z, qx, qy, qz, qw] is the same pose.
    np.testing.assert_allclose(armkit.pose_error(X[3], seven), np.zeros(6), atol=1e-12)


def test_fk_reads_strided_and_integer_input_by_conversion(chain):
    q = np.zeros((4, 2 * chain.dof))[:, ::2]  # not contiguous: converted, same answer
    np.testing.assert_allclose(chain.fk_batch(q), chain.fk_batch(np.zeros((4, chain.dof))))
    np.testing.assert_allclose(chain.fk(np.zeros(chain.dof, dtype=int)), chain.fk(np.zeros(chain.dof)))


def test_jacobian_matches_finite_differences(chain):
    q = np.array([0.2, -0.4, 0.6, 0.3, -0.2, 0.1])
    J = chain.jacobian(q)
    assert J.shape == (6, chain.dof)
    h = 1e-6
    for k in range(chain.dof):
        dq = np.zeros(chain.dof)
        dq[k] = h
        dp = (chain.fk(q + dq)[:3, 3] - chain.fk(q - dq)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(J[:3, k], dp, atol=1e-6)
    Jb = chain.jacobian_batch(np.stack([q, q]), frame="tool")
    np.testing.assert_allclose(Jb[1], chain.jacobian(q, frame="tool"))
    with pytest.raises(ValueError):
        chain.jacobian(q, frame="elsewhere")


def test_wrong_sizes_are_errors_not_crashes(chain):
    with pytest.raises(armkit.InvalidArgument, match="6"):
        chain.fk(np.zeros(5))
    with pytest.raises(armkit.InvalidArgument):
        chain.fk_batch(np.zeros((3, 5)))
    with pytest.raises(armkit.InvalidArgument):
        chain.fk_batch(np.full((2, 6), np.nan))
    with pytest.raises(armkit.InvalidArgument):
        armkit.pose_error(np.eye(3), np.eye(4))


def test_chain_between_named_links_with_a_tool_frame(robot):
    tcp = armkit.pose([0, 0, 0.05])
    c = robot.chain(robot.root_link, robot.default_tip, tcp=tcp)
    plain = robot.chain()
    q = plain.neutral()
    np.testing.assert_allclose(c.fk(q), plain.fk(q) @ tcp, atol=1e-12)
    qm = c.to_model(q)
    np.testing.assert_allclose(c.from_model(qm), q)


def test_robots_and_chains_pickle(robot):
    import pickle

    c = robot.chain(tcp=armkit.pose([0, 0, 0.02]))
    back = pickle.loads(pickle.dumps(c))
    q = c.neutral() + 0.1
    np.testing.assert_allclose(back.fk(q), c.fk(q))
    assert pickle.loads(pickle.dumps(robot)).position_names == robot.position_names
