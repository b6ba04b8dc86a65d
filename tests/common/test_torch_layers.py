import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_mqlc.common.torch_layers import (
    DenseGCNLayer,
    HEnvExtractor,
    HOriExtractor,
    HSurExtractor,
    MQLCExtractor,
    normalized_adjacency,
)


def test_adjacency_is_symmetric_normalised_with_self_loops_and_masks():
    positions = th.tensor([[[0.0, 0.0], [10.0, 0.0], [100.0, 0.0], [5.0, 0.0]]])
    present = th.tensor([[1.0, 1.0, 1.0, 0.0]])  # node 3 is padding, though close
    adj = normalized_adjacency(positions, present, edge_radius=50.0)[0]
    a = th.tensor([[1.0, 1, 0, 0], [1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])  # A + I
    d = a.sum(1).rsqrt()
    assert th.allclose(adj, d[:, None] * a * d[None, :])


def test_gcn_layer_is_adjacency_times_linear():
    layer = DenseGCNLayer(2, 3)
    x, adj = th.rand(2, 4, 2), th.rand(2, 4, 4)
    assert th.allclose(layer(x, adj), adj @ (x @ layer.linear.weight.T + layer.linear.bias))


def random_obs(*shape):
    obs = th.rand(*shape, 5, 5) * 2 - 1
    obs[..., 0] = 1.0
    obs[..., -1, :] = 0.0  # last row absent
    return obs


@pytest.mark.parametrize("shape", [(5, 5), (3, 5, 5)])
def test_extractor_dims(shape):
    space = spaces.Box(-1, 1, shape, dtype=np.float32)
    obs = random_obs(4, *shape[:-2])
    assert MQLCExtractor(space)(obs).shape == (4, 520)  # Table 2: 256 + 8 + 256
    assert HSurExtractor(space)(obs).shape == (4, 256)
    assert HEnvExtractor(space)(obs).shape == (4, 8)
    assert HOriExtractor(space)(obs).shape == (4, 256)


def test_graph_features_ignore_padding_rows():
    space = spaces.Box(-1, 1, (5, 5), dtype=np.float32)
    h_sur, h_env = HSurExtractor(space, gcn_dim=8), HEnvExtractor(space)
    obs = random_obs(2)
    other = obs.clone()
    other[:, -1, 1:] = 0.9  # garbage in an absent row
    assert th.allclose(h_sur(obs), h_sur(other)) and th.allclose(h_env(obs), h_env(other))


def test_bad_space():
    with pytest.raises(ValueError, match=r"Box observation of shape \(V, F\) or \(N, V, F\), got shape \(4,\)"):
        MQLCExtractor(spaces.Box(-1, 1, (4,), dtype=np.float32))
    with pytest.raises(TypeError, match="Box observation"):  # the type, as check_joint_spaces
        MQLCExtractor(spaces.Discrete(4))
