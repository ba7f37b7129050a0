import numpy as np
import pytest
import torch

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.retarget import losses
from lerobot_anydexrt.retarget.mlp import ContactClassifier, FingertipMapper

F, B = 2, 128


def _robot(seed=0, n=2000):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, size=(n, F, 3)) * np.array([1.0, 0.5, 0.8])
    frames = np.broadcast_to(np.eye(3), (n, F, 3, 3)).copy()
    return pts, frames


def _human(seed=1):
    return torch.as_tensor(np.random.default_rng(seed).uniform(-1, 1, size=(F, B, 3)), dtype=torch.float32)


def _steps(loss_fn, n=15, lr=3e-3, seed=0):
    """Loss before and after n Adam steps on a fresh mapper."""
    mapper = FingertipMapper(F, torch.Generator().manual_seed(seed))
    opt = torch.optim.Adam(mapper.parameters(), lr=lr)
    values = []
    for _ in range(n):
        loss = loss_fn(mapper)
        values.append(float(loss.detach()))
        opt.zero_grad()
        loss.backward()
        opt.step()
    return values[0], float(loss_fn(mapper).detach())


def test_robot_index_finds_true_nearest_and_dedups_curves():
    pts, frames = _robot()
    frames[:, 1] = np.eye(3)[[1, 2, 0]]
    index = losses.RobotIndex(pts, frames)
    y = _human() * 1.5
    pos, rot = index.nearest(y)
    for f in range(F):
        brute = pts[np.linalg.norm(pts[None, :, f] - y[f].numpy()[:, None].astype(np.float64), axis=-1).argmin(1), f]
        np.testing.assert_allclose(pos[f].numpy(), brute, atol=1e-6)
    torch.testing.assert_close(rot[1, 0], torch.as_tensor(np.eye(3)[[1, 2, 0]], dtype=torch.float32))
    t = np.linspace(0, 1, 50_000)
    curve = np.stack([np.cos(t), np.sin(t), 0 * t], -1)[:, None].repeat(F, 1)
    small = losses.RobotIndex(curve, np.broadcast_to(np.eye(3), (*curve.shape, 3)))
    assert max(small.sizes()) < 1000
    with pytest.raises(AnyDexRTError):
        losses.RobotIndex(pts, frames[:, :, :2])


def test_partial_chamfer_decreases():
    pts, frames = _robot()
    index = losses.RobotIndex(pts + 3.0, frames)  # far from where a fresh mapper puts its outputs
    x = _human()

    def fn(m):
        y = m.forward_fingers(x)
        return losses.partial_chamfer(y, index.nearest(y)[0])

    before, after = _steps(fn, lr=1e-2)
    assert after < 0.5 * before


def test_reverse_chamfer_decreases_and_only_chosen_points_get_gradient():
    robot = torch.as_tensor(_robot()[0][:256].transpose(1, 0, 2), dtype=torch.float32)
    x = _human() * 0.1

    def fn(m):
        return losses.reverse_chamfer(m.forward_fingers(x), robot)

    before, after = _steps(fn, lr=1e-2)
    assert after < 0.7 * before
    mapped = torch.zeros(F, 4, 3, requires_grad=True)
    with torch.no_grad():
        mapped[:, 0] = 5.0  # far from every robot sample: never chosen
    losses.reverse_chamfer(mapped, robot).backward()
    assert torch.all(mapped.grad[:, 0] == 0) and torch.any(mapped.grad[:, 1:] != 0)


def test_distance_preservation_decreases():
    x = _human()

    def fn(m):
        return losses.distance_preservation(x, m.forward_fingers(x), group=16)

    before, after = _steps(fn, lr=3e-3)
    assert after < 0.3 * before


def test_distance_preservation_matches_all_pairs_within_groups():
    x, y = _human(), _human(2)
    loss = losses.distance_preservation(x, y, group=32)
    g = 32
    total, count = 0.0, 0
    for f in range(F):
        for start in range(0, B, g):
            dx = torch.cdist(x[f, start : start + g].double(), x[f, start : start + g].double())
            dy = torch.cdist(y[f, start : start + g].double(), y[f, start : start + g].double())
            off = ~torch.eye(g, dtype=torch.bool)
            total += float(((dy - dx)[off] ** 2).sum())
            count += g * (g - 1)
    assert float(loss) == pytest.approx(total / count, rel=1e-4)
    assert float(losses.distance_preservation(x, 2 * x, group=32)) > 0
    assert float(losses.distance_preservation(x, -x + 1.0, group=32)) == pytest.approx(0.0, abs=1e-10)


def test_local_motion_decreases_and_is_frame_aware():
    x = _human()
    g = torch.Generator().manual_seed(0)
    dx = torch.nn.functional.normalize(torch.randn(F, B, 3, generator=g), dim=-1) * 0.05
    eye = torch.eye(3).expand(F, B, 3, 3)

    def fn(m):
        y = m.forward_fingers(torch.cat([x, x + dx], 1))
        return losses.local_motion(dx, y[:, B:] - y[:, :B], eye, eye)

    before, after = _steps(fn, n=30, lr=3e-3)
    assert after < before - 0.5
    # identical motion reads -1 in equal frames; rotating only the robot frame changes it
    assert float(losses.local_motion(dx, dx, eye, eye)) == pytest.approx(-1.0, abs=1e-6)
    rz = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rotated = (rz @ dx[..., None])[..., 0]
    assert float(losses.local_motion(dx, rotated, eye, rz.expand(F, B, 3, 3))) == pytest.approx(-1.0, abs=1e-6)
    assert float(losses.local_motion(dx, -dx, eye, eye)) == pytest.approx(1.0, abs=1e-6)


def test_anchor_alignment_decreases():
    x = _human()[:, :32]
    target = x[:, torch.randperm(32, generator=torch.Generator().manual_seed(0))] * 0.5 + 0.2

    def fn(m):
        return losses.anchor_alignment(m.forward_fingers(x), target)

    before, after = _steps(fn, n=30, lr=1e-2)
    assert after < 0.5 * before


def test_contact_bce_separates_toy_set():
    g = torch.Generator().manual_seed(0)
    x = torch.randn(128, 5, 3, generator=g) * 0.5
    labels = (torch.linalg.norm(x[:, 1:4] - x[:, :1], dim=-1) < 0.8).float()
    clf = ContactClassifier(3, g)
    opt = torch.optim.Adam(clf.parameters(), lr=1e-2)
    first = None
    for _ in range(100):
        loss = losses.contact_bce(clf.logits(x), labels)
        first = float(loss.detach()) if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert float(loss.detach()) < 0.5 * first
    accuracy = ((clf(x) > 0.5).float() == labels).float().mean()
    assert accuracy > 0.9


def test_duplicate_points_give_finite_gradients():
    x = torch.zeros(F, 8, 3)
    x[:, 4:] = 0.3  # two groups of exact duplicates
    mapper = FingertipMapper(F, torch.Generator().manual_seed(0))
    index = losses.RobotIndex(*_robot())
    y = mapper.forward_fingers(torch.cat([x, x], 1))  # a zero perturbation: zero response
    total = (
        losses.partial_chamfer(y[:, :8], y[:, :8].detach())  # zero distance to the "nearest" sample
        + losses.distance_preservation(x, y[:, :8], group=4)
        + losses.local_motion(
            torch.zeros(F, 8, 3), y[:, 8:] - y[:, :8], torch.eye(3).expand(F, 8, 3, 3), index.nearest(y[:, :8])[1]
        )
        + losses.anchor_alignment(y[:, :8], y[:, :8].detach())
        + losses.reverse_chamfer(y[:, :8], y[:, :8].detach())
    )
    total.backward()
    grads = torch.cat([p.grad.flatten() for p in mapper.parameters()])
    assert torch.all(torch.isfinite(grads)) and torch.isfinite(total)


def test_global_motion_compares_directions_in_the_wrist_frame_only():
    g = torch.Generator().manual_seed(1)
    dx = torch.randn(F, B, 3, generator=g)
    assert losses.global_motion(dx, 3.0 * dx).item() == pytest.approx(-1.0, abs=1e-5)
    assert losses.global_motion(dx, -dx).item() == pytest.approx(1.0, abs=1e-5)
    turned = torch.stack([-dx[..., 1], dx[..., 0], dx[..., 2]], -1)  # 90 degrees about z
    assert abs(losses.global_motion(dx[..., :2], turned[..., :2]).item()) < 1e-5


def test_global_motion_weights_each_finger_s_cosines():
    g = torch.Generator().manual_seed(2)
    dx = torch.randn(F, B, 3, generator=g)
    dy = dx.clone()
    dy[0] = -dx[0]  # the first finger moves against the human, the others with it
    weights = torch.ones(F)
    assert losses.global_motion(dx, dy, weights).item() == pytest.approx(losses.global_motion(dx, dy).item(), abs=1e-6)
    weights[0] = 3.0
    assert losses.global_motion(dx, dy, weights).item() == pytest.approx((3.0 - (F - 1)) / F, abs=1e-5)
