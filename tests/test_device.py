"""laeutils.core.device: the device setting, and OnDevice (a model called on its device, bf16 autocast per forward)."""
import warnings

import numpy as np
import pytest
import torch

from laeutils.core import device as D
from laeutils.core import params as P
from laeutils.core.checkpoint import load_checkpoint, save_checkpoint
from laeutils.reconstruction.training import TrainConfig, fit, saved_config


def test_the_names_match_the_parameter_schema():
    assert D.DEVICES == P.DEVICES and D.PRECISIONS == P.PRECISIONS


def test_auto_is_the_cpu_without_a_gpu_and_cuda_without_one_is_an_error(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert D.resolve("auto") == torch.device("cpu") and D.resolve("cpu") == torch.device("cpu")
    with pytest.raises(RuntimeError, match="device='cuda' but torch sees no GPU.*LAE_DEVICE=cpu"):
        D.resolve("cuda")
    with pytest.raises(ValueError, match="device='tpu' must be one of"):
        D.resolve("tpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert D.resolve("auto") == torch.device("cuda")


def test_lae_device_overrides_run_device_and_a_bad_value_is_named(smoke_params, monkeypatch):
    monkeypatch.setenv("LAE_DEVICE", "auto")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert smoke_params["run"]["device"] == "cpu" and D.device_for(smoke_params) == torch.device("cpu")
    monkeypatch.setenv("LAE_DEVICE", "gpu")
    with pytest.raises(ValueError, match="LAE_DEVICE='gpu' must be one of"):
        D.device_for(smoke_params)


def test_the_profiles_device_and_precision():
    paper, cpu = P.resolve_profile("paper"), P.resolve_profile("cpu")
    assert paper["run"]["device"] == "auto" and cpu["run"]["device"] == "cpu"
    assert {paper[s]["precision"] for s in ("recmae", "recmae_tps", "ae", "planning_rec")} == {"bf16"}  # mixed precision
    # fp32 on every CPU: bf16 is emulated (about 18x slower for the AE) where the CPU has no native bf16
    assert {cpu[s]["precision"] for s in ("recmae", "recmae_tps", "ae", "planning_rec")} == {"fp32"}


def _net():
    torch.manual_seed(0)
    return torch.nn.Sequential(torch.nn.Linear(16, 32), torch.nn.GELU(), torch.nn.Linear(32, 4))


def test_on_the_cpu_in_fp32_it_is_the_models_own_call_bit_for_bit():
    net, x = _net(), torch.randn(8, 16)
    run = D.OnDevice(net, "cpu", "fp32")
    assert torch.equal(run(x), net(x)) and run.device == torch.device("cpu")
    assert run.training == net.training and run.state_dict is not None  # attributes are the model's


def test_bf16_runs_in_bf16_and_returns_float32_close_to_fp32():
    net, x = _net(), torch.randn(64, 16)
    out, ref = D.OnDevice(net, "cpu", "bf16")(x), net(x)
    assert out.dtype == torch.float32 and out.device.type == "cpu"
    assert not torch.equal(out, ref)  # it really ran in bf16 (8 bits of mantissa)
    assert torch.allclose(out, ref, rtol=0.05, atol=0.05)
    with pytest.raises(ValueError, match="precision='fp16' must be one of"):
        D.OnDevice(net, "cpu", "fp16")


def test_each_call_sees_the_updated_weights_in_bf16():
    """The pitfall of one autocast region around a training loop: its bf16 weight copies are cached, so a later
    forward in the same region sees the old weights. OnDevice enters a region per call."""
    net, x = _net(), torch.randn(4, 16)
    run = D.OnDevice(net, "cpu", "bf16")
    before = run(x)
    with torch.no_grad():
        net[2].bias += 1.0
    assert torch.allclose(run(x) - before, torch.ones_like(before), atol=0.02)


def _loss(m, idx, gen):
    x = torch.randn(len(idx), 16, generator=gen)
    return ((m(x) - x[:, :4]) ** 2).mean(), {}


def _cfg(**kw):
    return TrainConfig(**{**dict(epochs=3, batch_size=4, lr=1e-2, weight_decay=0.0, warmup_epochs=0, checkpoint_every=1,
                                 seed=0, precision="fp32"), **kw})


def test_fit_in_bf16_learns_and_its_checkpoint_records_the_precision(tmp_path):
    net = _net()
    hist = fit(net, _loss, 32, _cfg(epochs=6, precision="bf16"), tmp_path / "c.pt", progress=False)
    assert hist[-1]["loss"] < 0.5 * hist[0]["loss"]  # not frozen at the initial weights
    assert load_checkpoint(tmp_path / "c.pt")["config"]["precision"] == "bf16"
    with pytest.raises(ValueError, match="another configuration"):  # an fp32 run does not continue a bf16 one
        fit(_net(), _loss, 32, _cfg(epochs=6), tmp_path / "c.pt", progress=False)


def test_a_checkpoint_from_before_precision_existed_resumes_as_fp32(tmp_path):
    fit(_net(), _loss, 32, _cfg(epochs=3), tmp_path / "c.pt", progress=False, stop_after_epochs=2)
    state = load_checkpoint(tmp_path / "c.pt")
    del state["config"]["precision"], state["sha256"]
    save_checkpoint(tmp_path / "c.pt", state)
    assert saved_config(load_checkpoint(tmp_path / "c.pt"))["precision"] == "fp32"
    hist = fit(_net(), _loss, 32, _cfg(epochs=3), tmp_path / "c.pt", progress=False)
    assert [h["epoch"] for h in hist] == [1, 2, 3]  # resumed: epochs 1-2 from the checkpoint


def test_native_bf16_reads_the_cpu_flags(tmp_path):
    (tmp_path / "amx").write_text("flags\t\t: fpu sse avx2 amx_bf16 amx_tile\n")
    (tmp_path / "avx2").write_text("flags\t\t: fpu sse avx2 fma\n")
    assert D.native_bf16(str(tmp_path / "amx")) and not D.native_bf16(str(tmp_path / "avx2"))
    assert not D.native_bf16(str(tmp_path / "missing"))


def test_emulated_bf16_on_the_cpu_warns_once_and_fp32_never(monkeypatch):
    monkeypatch.setattr(D, "native_bf16", lambda: False)
    D._warn_emulated_bf16.cache_clear()
    with pytest.warns(RuntimeWarning, match="precision"):
        D.OnDevice(torch.nn.Linear(2, 2), "cpu", "bf16")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        D.OnDevice(torch.nn.Linear(2, 2), "cpu", "bf16")  # once per process
        D.OnDevice(torch.nn.Linear(2, 2), "cpu", "fp32")


def test_training_and_the_learned_reconstructors_run_on_the_device_they_are_given(monkeypatch, tmp_path):
    """No process-wide device: fit and each learned reconstructor hand their own `device` argument to OnDevice
    (the CPU when none is given). The spy records the device asked for and runs on the CPU."""
    from laeutils.reconstruction.ae import AEReconstructor, CompletionAE
    from laeutils.reconstruction.learned import Normaliser
    from laeutils.reconstruction.recmae import RecMAE
    from laeutils.reconstruction.recmae_fit import RecMAEReconstructor
    from laeutils.reconstruction.recmae_residual import RecMAETPS, RecMAETPSReconstructor

    seen, init = [], D.OnDevice.__init__

    def spy(self, model, device="cpu", precision="fp32"):
        seen.append(str(torch.device(device)))
        init(self, model, "cpu", precision)

    monkeypatch.setattr(D.OnDevice, "__init__", spy)
    assert not hasattr(D, "use") and not hasattr(D, "current")
    fit(_net(), _loss, 8, _cfg(epochs=1), tmp_path / "c.pt", progress=False, device="meta")
    arch = dict(frames=4, size=(16, 16), patch=(2, 4, 4), dim=16, encoder_layers=1, decoder_layers=1, heads=2,
                mlp_ratio=2.0)
    norm, obs = Normaliser(-70.0, 10.0), np.full((1, 4, 16, 16), -70.0, np.float32)
    mask = np.zeros((1, 16, 16), bool)
    mask[0, 3, 5] = mask[0, 10, 2] = mask[0, 12, 12] = True
    for rec in (RecMAEReconstructor(RecMAE(**arch), norm, r_patch=0.0, device="meta"),
                RecMAETPSReconstructor(RecMAETPS(**arch), norm, cell_m=4.0, r_patch=0.0, device="meta"),
                AEReconstructor(CompletionAE(frames=4, width=4, latent=8), norm, device="meta"),
                AEReconstructor(CompletionAE(frames=4, width=4, latent=8), norm)):
        rec.reconstruct(obs, mask)
    assert seen == ["meta"] * 4 + ["cpu"]


def test_setup_resolves_the_device_into_the_stage_and_finish_records_it(tmp_path, monkeypatch):
    from laeutils.pipeline import runtime

    monkeypatch.setenv("LAE_DEVICE", "cpu")
    stage = runtime.setup({"profile": "smoke", "params_path": None, "out_dir": str(tmp_path / "r"),
                           "data_dir": str(tmp_path / "d")})
    assert stage.device == torch.device("cpu")
    assert stage.finish("xx")["device"] == "cpu"


def test_cpu_record_names_the_model_and_the_simd_flags_that_decide_float_speed(tmp_path):
    from laeutils.core.device import cpu_record

    f = tmp_path / "cpuinfo"
    f.write_text("processor\t: 0\nmodel name\t: Some CPU 9000\nflags\t\t: fpu sse2 avx2 avx512f amx_tile amx_bf16\n")
    assert cpu_record.__wrapped__(str(f)) == {"model": "Some CPU 9000", "simd": ["avx2", "avx512f", "amx_bf16", "amx_tile"]}
    assert cpu_record.__wrapped__(str(tmp_path / "none")) == {"model": "unknown", "simd": []}
