"""The batch FM engine equals M separate FM runs, bit for bit."""
import numpy as np
import pytest

import fieldahrs as fa
from fieldahrs import native
from fieldahrs.front import _HAS_LAST, _TACC
from fieldahrs.batch import BatchFM
from fieldahrs.sim.synthetic import from_rates


def runs(M=5, n=1500, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    w = np.column_stack([0.2 * np.sin(0.5 * t), 0.15 * np.cos(0.3 * t), 0.25 + 0.1 * np.sin(0.1 * t)])
    m = from_rates(w, 0.01, x0=(0.1, -0.1, 0.5), mag_bias=(5.0, -3.0, 8.0))
    G = np.stack([m.gyro + rng.normal(scale=0.003, size=m.gyro.shape) for _ in range(M)], 1)
    A = np.stack([m.acc + rng.normal(scale=0.03, size=m.acc.shape) for _ in range(M)], 1)
    Mg = np.stack([m.mag + rng.normal(scale=0.3, size=m.mag.shape) for _ in range(M)], 1)
    # bad samples in some runs
    G[500:520, 1] = np.nan
    A[700:710, 2] = 0.0
    Mg[900:950, 3] = np.nan
    A[300:310, 4, 2] = -40.0
    G[1000:1005, 0, 1] = np.inf
    return G, A, Mg


@pytest.mark.parametrize("kw", [{}, {"bias_compensation": True}, {"bias_compensation": True, "horizontal_mag": True}],
                         ids=["FM", "FM+bias", "FM+horizontal+bias"])
def test_batch_equals_separate_runs(kw):
    G, A, Mg = runs()
    M = G.shape[1]
    b = BatchFM(M, **kw)
    out = np.array([b.step(G[k], A[k], Mg[k], 0.01) for k in range(len(G))])
    status = []
    for j in range(M):
        r = fa.run(fa.FM(**kw), G[:, j], A[:, j], Mg[:, j], 0.01)
        np.testing.assert_array_equal(out[:, j], r.euler)
        status.append(r.status[-1])
    np.testing.assert_array_equal(b.status, status)
    ref = fa.FM(**kw)
    fa.run(ref, G[:, 2], A[:, 2], Mg[:, 2], 0.01)
    np.testing.assert_allclose(b.P[2], ref.P, atol=1e-15)
    np.testing.assert_allclose(b.mag_bias[2], ref.mag_bias, atol=1e-12)


@pytest.mark.skipif(not native.AVAILABLE, reason=native.REASON or "C kernel not built")
@pytest.mark.parametrize("kw", [{}, {"bias_compensation": True}, {"bias_compensation": True, "horizontal_mag": True}],
                         ids=["FM", "FM+bias", "FM+horizontal+bias"])
def test_c_lanes_equal_the_interpreted_batch(kw):
    """13 runs with bad samples: the C lanes (fa_fm_lanes) and the interpreted fallback
    (fm_step on list vectors, as without the kernel) leave every state number and status equal,
    bit for bit, after every sample."""
    G, A, Mg = runs(M=13, n=400, seed=3)
    G[200:205, 7] = np.nan
    b, ref = BatchFM(13, **kw), BatchFM(13, **kw)
    for k in range(len(G)):
        b.step(G[k], A[k], Mg[k], 0.01)
        prm, bprm = ref._prm()
        ref._step_interpreted(prm.tolist(), bprm.tolist(), [G[k], A[k], Mg[k]], 0.01)
        assert np.array_equal(b._W.view(np.int64), ref._W.view(np.int64)), k
        np.testing.assert_array_equal(b.status, ref.status)


@pytest.mark.skipif(not native.AVAILABLE, reason=native.REASON or "C kernel not built")
def test_c_lanes_check_their_arrays():
    b = BatchFM(3)
    prm, bprm = b._prm()
    z = np.zeros((3, 3))
    st = np.zeros(3, dtype=np.int64)
    assert b._B.shape == (1, native.LANE_ROW, native.LANE_BLOCK)
    with pytest.raises(ValueError, match="W"):
        native.fm_lanes(np.zeros((2, native.LANE_ROW)), prm, bprm, z, z, z, 0.01, st)
    with pytest.raises(ValueError, match="W"):                # rows, not blocks
        native.fm_lanes(np.zeros((3, native.LANE_ROW)), prm, bprm, z, z, z, 0.01, st)
    with pytest.raises(TypeError, match="status"):
        native.fm_lanes(b._B, prm, bprm, z, z, z, 0.01, np.zeros(3))
    with pytest.raises(ValueError, match="gyro"):
        native.fm_lanes(b._B, prm, bprm, np.zeros((3, 3))[:, ::2], z, z, 0.01, st)
    with pytest.raises(ValueError, match="W"):
        native.fm_lanes(b._B[:, :, ::-1], prm, bprm, z, z, z, 0.01, st)


def test_batch_blocks_aligned():
    """_B starts on a 64-byte boundary (whole cache lines per block row, for the lanes' vector
    loads), C-contiguous, also after reset()."""
    for M in (1, 16, 37, 1000, 10_000):
        b = BatchFM(M)
        assert b._B.ctypes.data % 64 == 0 and b._B.flags["C_CONTIGUOUS"], M
        b.reset()
        assert b._B.ctypes.data % 64 == 0, M


def test_batch_blocks_layout():
    """Run j's state is the column _B[j // LANE_BLOCK, :, j % LANE_BLOCK]; _W and the outputs read
    it as rows (copies), M = 37 in three blocks, the last partial."""
    M, L = 37, native.LANE_BLOCK
    b = BatchFM(M, bias_compensation=True)
    assert b._B.shape == (3, native.LANE_ROW, L)
    b._B[...] = np.arange(b._B.size, dtype=float).reshape(b._B.shape)
    W = b._W
    assert W.shape == (M, native.LANE_ROW)
    for j in (0, 15, 16, 36):
        np.testing.assert_array_equal(W[j], b._B[j // L, :, j % L])
    np.testing.assert_array_equal(b.x, W[:, :3])
    np.testing.assert_array_equal(b.mag_bias, W[:, native.FM_STATE_SIZE + 3:native.FM_STATE_SIZE + 6])
    W[:] = 0.0
    b.x[:] = 0.0
    assert b._B[2, 0, 4] == 2 * native.LANE_ROW * L + 4


def test_batch_handles_everything_fm_does():
    """Sensor ranges, x0, invalid and gap steps, and a first step without a magnetometer."""
    G, A, Mg = runs(M=5, n=1200, seed=5)
    Mg[0, 1] = np.nan                         # no valid field at the first step of run 1
    G[100:110, 2] = 3.0                       # saturates the gyro range of run 2
    kw = dict(bias_compensation=True, gyro_range=2.0, acc_range=30.0, mag_range=150.0, x0=(0.1, -0.1, 0.5))
    dts = np.full(len(G), 0.01)
    dts[[200, 201, 300]] = (0.0, np.nan, 5.0)  # invalid steps and a gap
    b = BatchFM(5, **kw)
    out, st = [], []
    for k in range(len(G)):
        out.append(b.step(G[k], A[k], Mg[k], dts[k]))
        st.append(b.status.copy())
    out, st = np.array(out), np.array(st)
    assert (st[200] & fa.Status.DT_INVALID).all() and (st[300] & fa.Status.DT_GAP).all()
    assert st[105, 2] & fa.Status.SATURATED
    for j in range(5):
        r = fa.run(fa.FM(**kw), G[:, j], A[:, j], Mg[:, j], dts)
        np.testing.assert_array_equal(out[:, j], r.euler)
        np.testing.assert_array_equal(st[:, j], r.status)
        np.testing.assert_array_equal(b.mag_bias[j], r.mag_bias[-1])
    b.reset()
    np.testing.assert_array_equal(b.x, np.tile((0.1, -0.1, 0.5), (5, 1)))


def test_batch_rejects_bad_shapes():
    with pytest.raises(ValueError, match="M"):
        BatchFM(0)
    with pytest.raises(ValueError, match="gyro_range"):
        BatchFM(3, gyro_range=-5.0)
    b = BatchFM(2)
    with pytest.raises(ValueError, match="shape"):
        b.step(np.zeros((3, 3)), np.zeros((2, 3)), np.zeros((2, 3)), 0.01)


@pytest.mark.parametrize("kw", [{}, {"bias_compensation": True}, {"bias_compensation": True, "horizontal_mag": True},
                                {"gate": False}, {"bias_compensation": True, "horizontal_mag": True, "gate": False}],
                         ids=["FM", "FM+bias", "FM+horizontal+bias", "FM-nogate", "FM+horizontal+bias-nogate"])
def test_lanes_mixed_with_faults_equal_separate_runs(kw):
    """37 runs (not a multiple of the lanes' block): most samples on the common path (the vectorised
    lanes, lanes.c), faults on some runs only (NaN, saturation, a norm off, a late start, gate trips
    from outliers and a heading jump), gaps and invalid steps for all; every run's every output and
    status equals its separate FM run's, bit for bit, and the final states too."""
    M = 37
    G, A, Mg = runs(M=M, n=700, seed=11)
    G[50:53, 6] = np.nan
    G[80:90, 9, 0] = 40.0                        # beyond gyro_range
    A[120:125, 10] *= 1.6                        # |a| off gravity
    A[:40, 12] = 0.0                             # no accelerometer: run 12 starts late
    Mg[:60, 13] = np.nan                         # no field: run 13 starts late
    Mg[200:203, 14] *= -1.0                      # field outliers (gate)
    Mg[300:, 15] = Mg[300:, 15] @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # heading jump
    A[400:402, 16] = A[400:402, 16] @ np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    Mg[500:505, 17] = 1e-9                       # degenerate field
    G[600, 18] = 1e300
    dts = np.full(len(G), 0.01)
    dts[[150, 151, 250]] = (0.0, np.nan, 5.0)    # invalid steps and a gap, all runs
    kw = dict(kw, gyro_range=30.0)
    b = BatchFM(M, **kw)
    out, st = [], []
    for k in range(len(G)):
        out.append(b.step(G[k], A[k], Mg[k], dts[k]))
        st.append(b.status.copy())
    out, st, W = np.array(out), np.array(st), b._W     # (b._W: the rows, a copy made once)
    assert (st == 0).mean() > 0.8                # the lanes did most of it
    assert (st & (fa.Status.ACC_GATED | fa.Status.MAG_GATED)).any() or kw.get("gate") is False
    for j in range(M):
        one = fa.FM(**kw)
        r = fa.run(one, G[:, j], A[:, j], Mg[:, j], dts)
        np.testing.assert_array_equal(out[:, j], r.euler)
        np.testing.assert_array_equal(st[:, j], r.status)
        assert np.array_equal(b.x[j].view(np.int64), np.asarray(one.x).view(np.int64))
        assert np.array_equal(b.P[j].view(np.int64), np.asarray(one.P).view(np.int64))
        np.testing.assert_array_equal(b.mag_bias[j], r.mag_bias[-1])
        # the whole state row, FM's state vector then the bias filter's, but for FM's K bookkeeping
        # (slots _HAS_LAST.._TACC: a separate FM keeps it for FM.K, BatchFM keeps none)
        row = np.concatenate((np.asarray(one._xs, float), np.asarray(one.bias_filter._a, float)))
        used = np.r_[0:_HAS_LAST, _TACC:len(row)]
        assert np.array_equal(W[j, used].view(np.int64), row[used].view(np.int64)), used[W[j, used] != row[used]]
