import torch

from lerobot_anydexrt.retarget.mlp import BatchedMLP, ContactClassifier, FingertipMapper


def _per_net(mlp: BatchedMLP, s: int, x: torch.Tensor) -> torch.Tensor:
    h = x
    for i in range(mlp.n_layers):
        w, b = mlp.layer(i)
        h = h @ w[s] + b[s, 0]
        if i < mlp.n_layers - 1:
            h = torch.relu(h)
    return h


def test_batched_mlp_equals_per_net_loop():
    g = torch.Generator().manual_seed(0)
    mlp = BatchedMLP(5, (3, 16, 16, 3), g)
    x = torch.randn(5, 7, 3)
    out = mlp(x)
    assert out.shape == (5, 7, 3)
    for s in range(5):
        torch.testing.assert_close(out[s], _per_net(mlp, s, x[s]))


def test_mapper_shapes_finger_independence_and_stable_names():
    mapper = FingertipMapper(4, torch.Generator().manual_seed(0))
    x = torch.randn(2, 6, 4, 3)
    y = mapper(x)
    assert y.shape == (2, 6, 4, 3)
    torch.testing.assert_close(
        mapper.forward_fingers(x.reshape(12, 4, 3).transpose(0, 1)).transpose(0, 1), y.reshape(12, 4, 3)
    )
    # changing one finger's input leaves the other fingers' outputs untouched
    x2 = x.clone()
    x2[..., 1, :] += 1.0
    y2 = mapper(x2)
    torch.testing.assert_close(y2[..., [0, 2, 3], :], y[..., [0, 2, 3], :])
    assert not torch.allclose(y2[..., 1, :], y[..., 1, :])
    names = {k: tuple(v.shape) for k, v in mapper.state_dict().items()}
    assert names == {
        "net.w0": (4, 3, 128),
        "net.b0": (4, 1, 128),
        "net.w1": (4, 128, 128),
        "net.b1": (4, 1, 128),
        "net.w2": (4, 128, 3),
        "net.b2": (4, 1, 3),
    }


def test_generator_makes_initialisation_reproducible():
    a = FingertipMapper(5, torch.Generator().manual_seed(3)).state_dict()
    b = FingertipMapper(5, torch.Generator().manual_seed(3)).state_dict()
    c = FingertipMapper(5, torch.Generator().manual_seed(4)).state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not torch.equal(a["net.w0"], c["net.w0"])


def test_contact_classifier_pairs_thumb_with_each_finger():
    clf = ContactClassifier(3, torch.Generator().manual_seed(0))
    x = torch.randn(8, 5, 3)
    p = clf(x)
    assert p.shape == (8, 3) and torch.all((p > 0) & (p < 1))
    torch.testing.assert_close(clf(x[:, :4]), p)  # the pinky is ignored by a 3-pair classifier
    # pair i depends on the thumb and finger i + 1 only
    x2 = x.clone()
    x2[:, 2] += 1.0
    p2 = clf(x2)
    torch.testing.assert_close(p2[:, [0, 2]], p[:, [0, 2]])
    assert not torch.allclose(p2[:, 1], p[:, 1])
    pair = torch.cat([x[:, 0], x[:, 3]], dim=-1)
    torch.testing.assert_close(clf.logits(x)[:, 2], _per_net(clf.net, 2, pair)[:, 0])
    assert clf(torch.randn(5, 3)).shape == (3,)
