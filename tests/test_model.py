from __future__ import annotations

from pathlib import Path

import pytest
import torch
import torch.nn.functional as F
import torchvision

from trailtr_pl.grid import PAPER_GRID, GridSpec
from trailtr_pl.model.backbone import Backbone
from trailtr_pl.model.criterion import SetCriterion
from trailtr_pl.model.decoder import Decoder
from trailtr_pl.model.trailtr import TrailTR, interpolation_matrix

CONF = Path(__file__).resolve().parents[1] / "conf"
H, W, M = 32, 64, 20


def tiny(**kwargs) -> TrailTR:
    args = dict(
        grid=GridSpec(bins=3, speed_channel=False, num_points=M),
        backbone="resnet18",
        d_model=32,
        num_heads=4,
        num_layers=2,
        dim_feedforward=64,
        num_queries=5,
        num_queries_one2many=7,
    )
    return TrailTR(**(args | kwargs))


@pytest.mark.parametrize("batch", [1, 3])
@pytest.mark.parametrize("name", ["resnet18", "resnet50"])
def test_backbone_shapes(batch, name):
    backbone = Backbone(name=name, in_channels=7, d_model=32, out_levels=(3, 4, 5))
    features = backbone(torch.randn(batch, 7, 100, 200))
    assert [f.shape for f in features] == [(batch, 32, 13, 25), (batch, 32, 7, 13), (batch, 32, 4, 7)]


def test_backbone_drops_unused_stages_and_loads_local_weights(tmp_path):
    backbone = Backbone(name="resnet18", in_channels=3, d_model=32, out_levels=(2, 3))
    assert len(backbone.stages) == 2  # layer3/layer4 not built: no unused parameters under DDP
    assert [f.shape[-2:] for f in backbone(torch.randn(1, 3, H, W))] == [(8, 16), (4, 8)]
    state = torchvision.models.resnet18(weights=None).state_dict()  # RGB stem: does not fit 7 channels
    state["layer1.0.conv1.weight"] = torch.full_like(state["layer1.0.conv1.weight"], 0.5)
    path = tmp_path / "r18.pt"
    torch.save(state, path)
    with pytest.warns(UserWarning, match="missing keys"):
        loaded = Backbone(name="resnet18", in_channels=7, d_model=32, weights=str(path))
    assert torch.all(loaded.stages[0][0].conv1.weight == 0.5)


@pytest.mark.parametrize("batch", [1, 3])
def test_decoder_shapes(batch):
    decoder = Decoder(num_layers=2, d_model=32, num_heads=4, dim_feedforward=64, num_levels=2, num_sampling_points=2)
    x, pos = torch.randn(batch, 6, 4, 32), torch.randn(batch, 6, 4, 32)
    features = [torch.randn(batch, 32, 4, 8), torch.randn(batch, 32, 2, 4)]
    hidden, points = decoder(x, pos, torch.rand(batch, 6, 4, 2), features)
    assert [h.shape for h in hidden] == [(batch, 6, 4, 32)] * 2
    assert [p.shape for p in points] == [(batch, 6, 4, 2)] * 2
    assert all(((p > 0) & (p < 1)).all() for p in points)


@pytest.mark.parametrize("batch", [1, 3])
def test_output_contract(batch):
    model = tiny()
    out = model(torch.randn(batch, 3, H, W))
    assert out["pred_points"].shape == (batch, 5, M, 2) and out["pred_logits"].shape == (batch, 5, 1)
    assert len(out["aux_outputs"]) == 1 and out["aux_outputs"][0]["pred_points"].shape == (batch, 5, M, 2)
    o2m = out["one2many"]
    assert o2m["pred_points"].shape == (batch, 7, M, 2) and o2m["pred_logits"].shape == (batch, 7, 1)
    assert len(o2m["aux_outputs"]) == 1
    model.eval()
    out = model(torch.randn(batch, 3, H, W))
    assert "one2many" not in out and out["pred_points"].shape == (batch, 5, M, 2)


@pytest.mark.parametrize(("k", "m"), [(2, 20), (6, 20), (10, 20), (7, 13), (20, 20)])
def test_interpolation_matrix_agrees_with_numpy_interp(k, m):
    """Reference: each coordinate interpolated by np.interp from k knots at i / (k - 1) to m at j / (m - 1)."""
    import numpy as np

    rng = np.random.default_rng(k * 100 + m)
    points = rng.normal(size=(k, 2))
    knots, targets = np.linspace(0, 1, k), np.linspace(0, 1, m)
    expected = np.stack([np.interp(targets, knots, points[:, c]) for c in range(2)], axis=1)
    weights = interpolation_matrix(k, m)
    assert weights.shape == (m, k)
    np.testing.assert_allclose(weights.double().numpy() @ points, expected, atol=1e-6)
    assert torch.allclose(weights.sum(1), torch.ones(m))
    if k == m:
        assert torch.equal(weights, torch.eye(m))


def test_fewer_decoder_points_still_give_m_points_everywhere():
    model = tiny(decoder_points=6)
    assert model.point_embed.weight.shape[0] == 6
    out = model(torch.randn(2, 3, H, W))
    for group in (out, out["one2many"]):
        assert group["pred_points"].shape[2] == M
        assert all(layer["pred_points"].shape[2] == M for layer in group["aux_outputs"])
    loss = SetCriterion(grid=PAPER_GRID, one2many_repeats=2)(out, [{"points": torch.rand(2, M, 2)}] * 2)["loss"]
    loss.backward()
    assert model.point_embed.weight.grad is not None
    model.eval()
    assert model(torch.randn(1, 3, H, W))["pred_points"].shape == (1, 5, M, 2)
    with pytest.raises(ValueError, match="decoder_points"):
        tiny(decoder_points=M + 1)


def test_without_score_head():
    model = tiny(score_head=False, num_queries_one2many=0)
    out = model(torch.randn(2, 3, H, W))
    assert "pred_logits" not in out and "one2many" not in out
    assert all("pred_logits" not in aux for aux in out["aux_outputs"])
    losses = SetCriterion(grid=PAPER_GRID)(out, [{"points": torch.rand(2, M, 2)}, {"points": torch.rand(1, M, 2)}])
    assert "loss_cls" not in losses and losses["loss"].requires_grad


def query_grads(model: TrailTR, group: str, grid: torch.Tensor) -> torch.Tensor:
    """|d outputs of one group / d instance embeddings| per instance query, (Q_all,)."""
    model.zero_grad()
    out = model(grid)
    out = out["one2many"] if group == "o2m" else out
    layers = [out] + out["aux_outputs"]
    sum(layer["pred_points"].sum() + layer["pred_logits"].sum() for layer in layers).backward()
    return model.instance_embed.weight.grad.abs().sum(dim=1)


def test_group_mask_isolates_one2one_from_one2many(monkeypatch):
    torch.manual_seed(0)
    model, grid = tiny(dropout=0.0), torch.randn(2, 3, H, W)
    n = model.num_queries
    o2o, o2m = query_grads(model, "o2o", grid), query_grads(model, "o2m", grid)
    # Instances of one group see each other (inter-instance attention carries gradient) ...
    assert (o2o[:n] > 0).all() and (o2m[n:] > 0).all()
    # ... but never the other group: exactly zero, not just small.
    assert (o2o[n:] == 0).all() and (o2m[:n] == 0).all()
    # The check is meaningful: the inter-instance attention is the only path between groups, and without
    # the mask gradient flows through it.
    monkeypatch.setattr(model, "group_mask", lambda device=None: None)
    assert (query_grads(model, "o2o", grid)[n:] > 0).all()


def test_one2one_outputs_match_inference():
    # With the mask the extra training queries change nothing for the one-to-one group.
    torch.manual_seed(0)
    model, grid = tiny(dropout=0.0), torch.randn(2, 3, H, W)
    model.eval()
    with torch.no_grad():
        expected = model(grid)
        model.train()
        model.backbone.eval()  # batch-norm statistics are the only other train/eval difference
        got = model(grid)
    assert "one2many" in got
    torch.testing.assert_close(got["pred_points"], expected["pred_points"], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(got["pred_logits"], expected["pred_logits"], atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("preset", ["trailtr", "trailtr_small"])
def test_presets_instantiate(preset):
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("train", overrides=[f"model={preset}", "bins=6", "speed_channel=true"])
    net, criterion = instantiate(cfg.model.net), instantiate(cfg.model.criterion)
    assert isinstance(net, TrailTR) and isinstance(criterion, SetCriterion)
    assert net.backbone.stem[0].in_channels == 7  # bins + speed channel, from the top-level keys
    assert net.backbone.proj[0][0].in_channels == (512 if preset == "trailtr" else 128)
    assert net.num_queries == (70 if preset == "trailtr" else 30)


def straight(u0: float, v0: float, u1: float, v1: float) -> torch.Tensor:
    t = torch.linspace(0, 1, M)[:, None]
    return torch.tensor([u0, v0]) * (1 - t) + torch.tensor([u1, v1]) * t


@pytest.mark.slow
def test_overfits_one_batch():
    """~12 s on one slow CPU core: 150 AdamW steps bring the matched L1 to ~0.01 (0.6 m on 60 m), AP@1.5 > 0.9."""
    torch.manual_seed(0)
    gts = [
        torch.stack([straight(0.05, 0.3, 0.95, 0.3), straight(0.95, 0.7, 0.05, 0.7)]),
        torch.stack(
            [straight(0.5, 0.05, 0.5, 0.95), straight(0.1, 0.1, 0.9, 0.9), straight(0.9, 0.2, 0.6, 0.5)]
        ),
    ]
    grid = torch.zeros(2, 3, H, W)
    for b, lines in enumerate(gts):  # draw the lines into channel 0 so the tiles differ
        for line in lines:
            dense = F.interpolate(line.T[None], size=200, mode="linear", align_corners=True)[0].T
            grid[b, 0, (dense[:, 1] * H).long().clamp(0, H - 1), (dense[:, 0] * W).long().clamp(0, W - 1)] = 1
    model = tiny(dropout=0.0, num_queries=8, num_queries_one2many=16)
    criterion = SetCriterion(grid=PAPER_GRID, one2many_repeats=2)
    targets = [{"points": g} for g in gts]
    optimiser = torch.optim.AdamW(model.parameters(), lr=1e-3)
    for _ in range(150):
        loss = criterion(model(grid), targets)["loss"]
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    model.eval()
    with torch.no_grad():
        out = model(grid)
    indices = criterion.matcher(out, targets)
    errors = [
        (out["pred_points"][b, q] - t["points"][g]).abs()
        for b, ((q, g), t) in enumerate(zip(indices, targets, strict=True))
    ]
    assert torch.cat([e.flatten() for e in errors]).mean() < 0.03  # started at ~0.2

    # The criterion: the overfitted batch scores AP@1.5 > 0.9 (default 60 x 30 m tile).
    from trailtr_pl.metrics import CenterlineAP
    from trailtr_pl.model.postprocess import predictions_in_metres

    metric = CenterlineAP(directed=True)
    scale = torch.tensor([60.0, 30.0])
    metric.update(predictions_in_metres(out, GridSpec()), [{"lines": g * scale - scale / 2} for g in gts])
    assert metric.compute()["AP@1.5"] > 0.9


def test_dense_head_and_nms_outputs():
    model = tiny(dense_head=True, direction_bins=8, nms_distance_m=1.0,
                 out_levels=(2, 3, 4, 5))
    out = model(torch.randn(2, 3, H, W))
    assert out["dense_logits"].shape == (2, 9, H // 4, W // 4)
    assert out["grid_size"] == (H, W) and out["dense_stride"] == 4
    assert "valid" not in out  # NMS is for inference only
    losses = SetCriterion(grid=PAPER_GRID)(out, [{"points": torch.rand(2, M, 2)}, {"points": torch.rand(1, M, 2)}])
    assert losses["loss_dense"].requires_grad
    model.eval()
    with torch.no_grad():
        out = model(torch.randn(2, 3, H, W))
    assert out["valid"].shape == (2, 5) and out["valid"].dtype == torch.bool
    assert out["valid"].any(dim=1).all()  # the best line of a tile always survives


def test_postprocessing_keeps_the_decoders_own_output_for_the_loss():
    torch.manual_seed(0)
    plain = tiny().eval()
    processed = tiny(ridge_search_m=2.0, ridge_rescore=True, support_scale=0.5, nms_distance_m=1.0).eval()
    processed.load_state_dict(plain.state_dict())
    grid = torch.rand(2, 3, H, W)
    with torch.no_grad():
        raw, out = plain(grid), processed(grid)
    assert "raw" not in raw
    assert torch.equal(out["raw"]["pred_points"], raw["pred_points"])
    assert torch.equal(out["raw"]["pred_logits"], raw["pred_logits"])
    assert not torch.equal(out["pred_points"], raw["pred_points"])  # snapped onto the random grid's ridges
    assert (out["pred_logits"] <= raw["pred_logits"] + 1e-5).all()  # rescoring only lowers scores


def test_shape_and_tile_rescoring_run_after_nms_on_the_kept_lines():
    torch.manual_seed(0)
    plain = tiny(nms_distance_m=1.0).eval()
    rescored = tiny(nms_distance_m=1.0, spacing_penalty=1.0, tile_score_power=1.0).eval()
    rescored.load_state_dict(plain.state_dict())
    grid = torch.rand(2, 3, H, W)
    with torch.no_grad():
        before, after = plain(grid), rescored(grid)
    assert torch.equal(after["valid"], before["valid"])  # NMS saw the network's own scores
    assert torch.equal(after["raw"]["pred_logits"], before["pred_logits"])
    scores = after["pred_logits"].squeeze(-1).sigmoid()
    top = torch.where(after["valid"], scores, torch.zeros_like(scores)).amax(-1)
    assert torch.allclose(top, torch.ones(2), atol=1e-4)  # power 1: every tile's best kept line scores 1
    with pytest.raises(ValueError, match="tile_score_power"):
        tiny(tile_score_power=2.0)


def test_half_turn_ensemble_fuses_both_views_and_keeps_the_first_for_the_loss():
    torch.manual_seed(0)
    grid_spec = GridSpec(bins=4, speed_channel=True, num_points=M)
    plain = tiny(grid=grid_spec).eval()
    ensemble = tiny(grid=grid_spec, half_turn_ensemble=True, nms_distance_m=1.0).eval()
    ensemble.load_state_dict(plain.state_dict())
    grid = torch.rand(2, 5, H, W)
    with torch.no_grad():
        first, out = plain(grid), ensemble(grid)
    assert out["pred_points"].shape == (2, 10, M, 2) and out["valid"].shape == (2, 10)
    assert out["valid"][:, :5].any(dim=1).all()
    # The first view is the same computation in a larger batch: equal up to the kernel's summation order
    # (exact on some CPUs, not on others).
    assert torch.allclose(out["raw"]["pred_points"], first["pred_points"], atol=1e-5)
    assert torch.allclose(out["raw"]["pred_logits"], first["pred_logits"], atol=1e-4)
    assert all(a["pred_points"].shape[0] == 2 for a in out["aux_outputs"])
    with pytest.raises(ValueError, match="score_head"):
        tiny(grid=grid_spec, half_turn_ensemble=True, score_head=False)
    with pytest.raises(ValueError, match="even number"):
        tiny(half_turn_ensemble=True)  # 3 bins


def test_nms_drops_a_duplicate_query():
    model = tiny(nms_distance_m=1.0).eval()
    points = straight(0.1, 0.5, 0.9, 0.5).expand(1, 5, M, 2).clone()
    points[0, 2:] += torch.tensor([0.0, 0.2])  # three lines 6 m away from the first two
    points[0, 4] += torch.tensor([0.0, 0.2])  # and one 6 m further
    logits = torch.tensor([[[3.0], [2.0], [1.0], [0.5], [0.1]]])
    valid = model.suppress({"pred_points": points, "pred_logits": logits})
    assert valid.tolist() == [[True, False, True, False, True]]


def test_paper_preset_keeps_the_paper_losses_and_the_quick_preset_the_new_switches():
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(str(CONF), version_base="1.3"):
        paper = compose("train", overrides=["profile=paper"])
        quick = compose("train", overrides=["experiment=quickstart"])
    assert paper.model.net.dense_head is False and paper.model.net.nms_distance_m is None
    assert paper.model.net.ridge_search_m is None and paper.model.net.support_scale is None
    assert quick.model.net.ridge_search_m == 1.25 and quick.model.net.ridge_rescore is True
    assert quick.model.net.ridge_nearest_ratio == 0.3 and paper.model.net.get("ridge_nearest_ratio") is None
    assert quick.model.net.ridge_fill_gaps is True and paper.model.net.ridge_fill_gaps is False
    assert paper.model.net.ridge_rescore is False
    assert paper.model.net.spacing_penalty is None and paper.model.net.tile_score_power is None
    assert quick.model.net.spacing_penalty == 1.0 and quick.model.net.tile_score_power == 0.5
    assert paper.model.criterion.quality_scale_m is None and paper.model.criterion.one2many_max_fill is None
    assert list(paper.model.net.out_levels) == [3, 4, 5] and paper.model.net.num_sampling_points == 4
    assert paper.model.net.grid.num_points == paper.data.num_points == 20
    assert quick.model.net.dense_head is True and quick.model.criterion.quality_scale_m == 1.0
