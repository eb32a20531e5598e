"""The graph's hand-tuned per-step paths give the bits of the library calls they stand in for.

Equivalence tests against independent implementations (not regression tests against this code's
own earlier output): mcap's own record writer for the bulk chunk layout, scipy's ``Rotation`` and
``Slerp`` for the numpy quaternion functions, scipy's ``least_squares(method="lm")`` for the cone
fit's solver.
"""

from __future__ import annotations


import numpy as np
import pytest
from mcap.data_stream import RecordBuilder
from mcap.records import Message, MessageIndex
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation, Slerp

from oedipus_ros.bag.writer import _FROM_HEADER, _pack_chunk
from oedipus_ros.coning import estimators as E
from oedipus_ros.magnetometer import quaternion as Q


def _stamped(rng: np.random.Generator, sec: int, nsec: int) -> bytes:
    body = bytes(rng.integers(0, 256, size=int(rng.integers(0, 60)), dtype=np.uint8))
    return b"\x00\x01\x00\x00" + sec.to_bytes(4, "little", signed=True) + nsec.to_bytes(4, "little") + body


def test_bulk_chunk_layout_equals_mcaps_message_records() -> None:
    """Records, sequence numbers, publish times from header stamps and message indexes: the bytes
    mcap's own ``Message.write`` / ``MessageIndex.write`` produce for the same messages."""
    rng = np.random.default_rng(11)
    sequence = np.zeros(6, dtype=np.int64)
    expected_seq = [0] * 6
    for _ in range(5):  # consecutive chunks: the sequence numbers carry over
        flat, ref, index = [], RecordBuilder(), {}
        for _ in range(int(rng.integers(1, 300))):
            cid = int(rng.integers(1, 6))
            log = int(rng.integers(0, 2**63))
            kind = int(rng.integers(0, 4))
            if kind == 0:  # publish time given
                data, key, pub = bytes(rng.integers(0, 256, size=int(rng.integers(0, 40)), dtype=np.uint8)), cid, int(rng.integers(0, 2**64, dtype=np.uint64))
            elif kind == 1:  # from the header stamp
                sec, nsec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
                data, key, pub = _stamped(rng, sec, nsec), cid + _FROM_HEADER, sec * 10**9 + nsec
            elif kind == 2:  # a negative stamp: no publish time, the log time stays
                data, key, pub = _stamped(rng, -int(rng.integers(1, 2**31)), 5), cid + _FROM_HEADER, log
            else:  # too short for a stamp
                data, key, pub = b"\x00\x01\x00\x00" + bytes(int(rng.integers(0, 8))), cid + _FROM_HEADER, log
            flat += [key, log, pub, data]
            index.setdefault(cid, []).append((log, ref.count))
            Message(channel_id=cid, sequence=expected_seq[cid], log_time=log, publish_time=pub, data=data).write(ref)
            expected_seq[cid] = (expected_seq[cid] + 1) & 0xFFFFFFFF
        chunk = _pack_chunk(flat, sequence)
        assert chunk.data == ref.end()
        assert list(chunk.indices) == list(index)  # first appearance, as mcap's ChunkBuilder
        for cid, records in index.items():
            b = RecordBuilder()
            MessageIndex(channel_id=cid, records=records).write(b)
            assert chunk.indices[cid] == b.end()
        logs = flat[1::4]
        assert (chunk.start, chunk.end, chunk.n) == (min(logs), max(logs), len(logs))


def test_slerp_matches_scipy() -> None:
    rng = np.random.default_rng(3)
    for trial in range(500):
        n = int(rng.integers(2, 25))
        q = rng.normal(size=(n, 4))
        if trial % 2:
            q /= np.linalg.norm(q, axis=1, keepdims=True)
        t = np.cumsum(rng.integers(1, 10, size=n)) * 0.05
        at = np.sort(rng.uniform(t[0], t[-1], size=int(rng.integers(1, 30))))
        at[0] = t[0] if trial % 3 == 0 else at[0]
        at[-1] = t[-1] if trial % 4 == 0 else at[-1]
        ref = Slerp(t, Rotation.from_quat(q))(at).as_quat()
        assert np.array_equal(Q.slerp(t, q, at), ref)


@pytest.mark.parametrize("theta, beta", [(0.05, 0.2), (0.3, 0.02), (0.15, 0.15)])
def test_cone_solver_matches_least_squares_lm(theta: float, beta: float) -> None:
    """_solve (leastsq with a cached Jacobian) lands on the bits of least_squares(method='lm')."""
    rng = np.random.default_rng(5)
    tau = np.linspace(-10.0, 10.0, 400)
    p_true = np.array([theta, beta, 0.4, 0.7, 0.1, -3.2, 1e-4, -2e-4])
    u = E._model(p_true, tau) + rng.normal(scale=2e-3, size=(tau.size, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for p0 in E._starts(tau, u):
        def to_p(y):
            p = y.copy()
            p[3] = y[3] ** 2
            return p

        def fun(y):
            return (E._model(to_p(y), tau) - u).ravel()

        def jac(y):
            J = E._model(to_p(y), tau, jac=True)[1].reshape(-1, E._NP)
            J[:, 3] *= 2.0 * y[3]
            return J

        y0 = p0.copy()
        y0[3] = np.sqrt(max(p0[3], 1e-12))
        r = least_squares(fun, y0, jac=jac, method="lm", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12,
                          max_nfev=400)
        got = E._solve(tau, u, p0)
        assert np.array_equal(got.x, to_p(r.x))
        m, J = E._model(to_p(r.x), tau, jac=True)
        assert np.array_equal(got.jac, J.reshape(-1, E._NP))


def test_cross_matches_numpy() -> None:
    from oedipus_ros.coning.measures import _cross

    rng = np.random.default_rng(7)
    for n in (1, 2, 10, 400):
        a = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-8, 8, size=(n, 1))
        b = rng.normal(size=(n, 3))
        assert np.array_equal(_cross(a, b), np.cross(a, b))
        z = np.broadcast_to([0.0, 0.0, 1.0], a.shape)
        assert np.array_equal(_cross(a, z), np.cross(a, z))


def test_quaternion_functions_match_rotation() -> None:
    """Each numpy quaternion function gives the bits of the public Rotation call it stands for, at
    random and at small angles (the series branches)."""
    rng = np.random.default_rng(8)
    for n in (1, 2, 25, 400):
        p, q = rng.normal(size=(n, 4)), rng.normal(size=(n, 4))
        q[: n // 2, :3] *= 10.0 ** rng.uniform(-9, -2, size=(n // 2, 1))  # near identity: |angle| < 1e-3 too
        v = rng.normal(size=(n, 3))
        R, P = Rotation.from_quat(q), Rotation.from_quat(p)
        qn, pn = Q.normalized(q), Q.normalized(p)
        assert np.array_equal(qn, R.as_quat())
        assert np.array_equal(Q.inverse(qn), R.inv().as_quat())
        assert np.array_equal(Q.as_matrix(qn), R.as_matrix())
        assert np.array_equal(Q.normalized(Q.compose(pn, qn)), (P * R).as_quat())
        assert np.array_equal(Q.as_rotvec(qn), R.as_rotvec())
        r = R.as_rotvec()
        assert np.array_equal(Q.from_rotvec(r), Rotation.from_rotvec(r).as_quat())
        assert np.array_equal(Q.apply(qn, v), R.apply(v).reshape(-1, 3))
        assert np.array_equal(Q.apply(qn, v[:1]), R.apply(v[0]).reshape(-1, 3))
        assert np.array_equal(Q.apply(qn[:1], v), R[0].apply(v).reshape(-1, 3))


def test_magnetometer_chain_matches_rotation() -> None:
    """The magnetometer's rotations (field into body, body into sensor, sensor back to body) give
    the bits of the public Rotation calls."""
    from oedipus_ros.magnetometer import Magnetometer
    from oedipus_ros.magnetometer.config import MagnetometerConfig

    rng = np.random.default_rng(9)
    cfg = MagnetometerConfig(mount=(0.1, -0.2, 0.3, float(np.sqrt(0.86))), bias=(1e-7, -2e-7, 3e-7))
    sensor = Magnetometer(cfg)
    mount = Rotation.from_quat(cfg.mount)
    for n in (1, 25):
        q, x = rng.normal(size=(n, 4)), rng.normal(size=(n, 3))
        body = Rotation.from_quat(q).inv().apply(cfg.field_vector).reshape(-1, 3)
        assert np.array_equal(sensor.body_field(q), body)
        assert np.array_equal(sensor.ideal(q), mount.inv().apply(body).reshape(-1, 3))
        s = (x - np.asarray(cfg.bias)) @ np.linalg.inv(cfg.gain_matrix).T
        assert np.array_equal(sensor.calibrate(x), mount.apply(s).reshape(-1, 3))


def _model_numpy(p, tau):  # noqa: ANN001, ANN202 - the cone model as numpy expressions (before the kernels)
    th0, be0, ph0, phd, ps0, psd, thd, bed = p
    th, be, ph, ps = th0 + thd * tau, be0 + bed * tau, ph0 + phd * tau, ps0 + psd * tau
    sb, cb = np.sin(be), np.cos(be)
    cph, sph = np.cos(ph), np.sin(ph)
    c, s = np.cos(th), np.sin(th)
    cps, sps = np.cos(ps), np.sin(ps)

    def apply(v0, v1, v2, out):  # noqa: ANN001, ANN202
        vy = c * v1 + s * v2
        vz = -s * v1 + c * v2
        out[:, 0] = cps * v0 + sps * vy
        out[:, 1] = -sps * v0 + cps * vy
        out[:, 2] = vz
        return out

    m = apply(sb * cph, -sb * sph, cb, np.empty(tau.shape + (3,)))
    w1y, w1z = -sb * sph, cb
    w2y = c * w1y + s * w1z
    w2z = -s * w1y + c * w1z
    J = np.empty(tau.shape + (3, 8))
    J[:, 0, 0] = sps * w2z
    J[:, 1, 0] = cps * w2z
    J[:, 2, 0] = -w2y
    apply(cb * cph, -cb * sph, -sb, J[:, :, 1])
    dphi = apply(-sb * sph, -sb * cph, 0.0, J[:, :, 2])
    J[:, :, 3] = dphi * tau[:, None]
    J[:, 0, 4] = m[:, 1]
    J[:, 1, 4] = -m[:, 0]
    J[:, 2, 4] = 0.0
    J[:, :, 5] = J[:, :, 4] * tau[:, None]
    J[:, :, 6] = J[:, :, 0] * tau[:, None]
    J[:, :, 7] = J[:, :, 1] * tau[:, None]
    return m, J


def test_cone_model_kernels_match_numpy_expressions() -> None:
    rng = np.random.default_rng(9)
    for n in (1, 7, 400):
        tau = np.sort(rng.uniform(-10.0, 10.0, size=n))
        if n > 1:
            tau[0] = -0.0 if n == 7 else tau[0]  # signed zeros propagate as in numpy
        for _ in range(20):
            p = rng.normal(size=8) * np.array([1, 1, 3, 1, 3, 4, 1e-3, 1e-3])
            m, J = E._model(p, tau, jac=True)
            m_ref, J_ref = _model_numpy(p, tau)
            assert np.array_equal(m, m_ref) and np.array_equal(J, J_ref)
            assert np.array_equal(np.signbit(J), np.signbit(J_ref))
