"""The `paper` profile runs: the paper-size RecMAE (D 768, 12 + 12 layers, 12 heads) builds, takes one
training step in the profile's precision (bf16 autocast per forward, as training.fit runs it on any device)
and reconstructs a batch on CPU (issue 12, item 4). Its parameter count is printed.

A CPU without native bf16 (no AVX-512 bf16 or AMX: an AMD EPYC with AVX2, say) emulates it about 18 times
slower, which makes one step of this 170 M-parameter model take many minutes; there the step runs in fp32
and the test still checks that the profile asks for bf16."""

import numpy as np
import torch

from laeutils.core import params as P
from laeutils.core.device import OnDevice, native_bf16
from laeutils.reconstruction.learned import Normaliser
from laeutils.reconstruction.recmae import RecMAE, model_config
from laeutils.reconstruction.recmae_fit import RecMAEReconstructor, recmae_loss


def test_the_paper_size_recmae_trains_one_step_and_reconstructs_a_batch():
    params = P.resolve_profile("paper")
    torch.manual_seed(0)
    model = RecMAE(**model_config(params))
    n_params = sum(p.numel() for p in model.parameters())
    print(f"paper-profile RecMAE: {n_params / 1e6:.1f} M parameters")
    # 12 + 12 ViT-Base blocks (7.08 M each: 4·768² + 2·4·768² weights, biases and norms) plus embeddings and heads
    assert 12 * 2 * 7.0e6 < n_params < 12 * 2 * 7.2e6 + 2e6
    t, (h, w) = params["dataset"]["frames_per_slot"], (64, 64)
    slots = torch.randn(2, t, h, w)
    opt = torch.optim.AdamW(model.parameters(), lr=params["recmae"]["lr"])
    before = [p.detach().clone() for p in model.parameters()][:3]
    assert params["recmae"]["precision"] == "bf16" and params["run"]["device"] == "auto"
    precision = params["recmae"]["precision"] if native_bf16() else "fp32"
    loss, info = recmae_loss(OnDevice(model, "cpu", precision), slots, torch.arange(2),
                             torch.Generator().manual_seed(0),
                             params["recmae"]["train_sensing_ratio"], params["recmae"]["r_patch"], std_db=10.0)
    loss.backward()
    opt.step()
    assert torch.isfinite(loss) and np.isfinite(info["mse_unobserved_db2"])
    assert any(not torch.equal(a, b) for a, b in zip(before, list(model.parameters())[:3]))
    rec = RecMAEReconstructor(model.eval(), Normaliser(-65.0, 10.0), r_patch=params["recmae"]["r_patch_inference"],
                              batch_size=2)
    mask = np.zeros((3, h, w), bool)
    mask[:, ::8, ::8] = True
    obs = np.where(mask[:, None], -65.0 + 10 * np.random.default_rng(0).standard_normal((3, t, h, w)), np.nan)
    out = rec.reconstruct(obs.astype(np.float32), mask)
    assert out.shape == (3, t, h, w) and np.isfinite(out).all()
