#!/usr/bin/env python3
"""PyTorch CPU baseline for benches/policy_train.rs and benches/policy_infer.rs.

Same MLP (48-256-256-256-12, ReLU), batch 256, Adam (lr 1e-3), L1 loss, 20480 synthetic rows,
shuffled every epoch, timed over epochs 2..4 (epoch 1 is warm-up) at 1 and 2 threads.
Also times batch-1 inference under torch.inference_mode().

    pip install torch safetensors
    python3 scripts/torch_bench.py                  # training samples/s + inference us/call
    python3 scripts/torch_bench.py --check DIR      # load a gaitlab checkpoint by name and
                                                    # compare against DIR/reference.json

On a shared, oversubscribed machine set OMP_WAIT_POLICY=PASSIVE for the 2-thread figure:
OpenMP's default spin-wait collapses when the cores are busy.
"""
import argparse
import json
import statistics
import time

import torch
from torch import nn

ROWS, INPUT, OUTPUT, EPOCHS, BATCH = 20480, 48, 12, 4, 256


class Mlp(nn.Module):
    """Linear layers named layers.{k} with ReLU between them: gaitlab's safetensors names."""

    def __init__(self, widths):
        super().__init__()
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:]))

    def forward(self, x):
        for layer in self.layers[:-1]:
            x = torch.relu(layer(x))
        return self.layers[-1](x)


def dataset():
    g = torch.Generator().manual_seed(0)
    x = torch.rand(ROWS, INPUT, generator=g) * 2 - 1
    y = torch.tanh(x[:, :OUTPUT] + 0.5 * x[:, OUTPUT:2 * OUTPUT] * x[:, 2 * OUTPUT:3 * OUTPUT])
    # Same preprocessing as gaitlab: z-score inputs and targets.
    x = (x - x.mean(0)) / x.std(0, unbiased=False)
    y = (y - y.mean(0)) / y.std(0, unbiased=False)
    return x.contiguous(), y.contiguous()


def train_bench(threads):
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    x, y = dataset()
    model = Mlp([INPUT, 256, 256, 256, OUTPUT])
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    loss_fn = nn.L1Loss()
    ends = []
    start = time.perf_counter()
    for _ in range(EPOCHS):
        perm = torch.randperm(ROWS)
        total = 0.0
        for i in range(0, ROWS, BATCH):
            idx = perm[i:i + BATCH]
            xb, yb = x[idx], y[idx]
            opt.zero_grad(set_to_none=True)
            loss = loss_fn(model(xb), yb)
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        ends.append(time.perf_counter() - start)
    seconds = ends[-1] - ends[0]
    samples = (EPOCHS - 1) * ROWS
    steps = (EPOCHS - 1) * -(-ROWS // BATCH)
    print(f"torch threads={threads}: {samples / seconds:.0f} samples/s, "
          f"{1e3 * seconds / steps:.3f} ms/step (final L1 {total / ROWS:.4f})")


def infer_bench():
    torch.set_num_threads(1)
    model = Mlp([INPUT, 256, 256, 256, OUTPUT]).eval()
    obs = torch.rand(1, INPUT)
    per_call = []
    with torch.inference_mode():
        for _ in range(200):
            model(obs)
        for _ in range(15):
            t = time.perf_counter()
            for _ in range(1000):
                model(obs)
            per_call.append((time.perf_counter() - t) * 1e3)
    print(f"torch batch-1 inference (1 thread): median {statistics.median(per_call):.2f} us/call")


def check(directory):
    from safetensors.torch import load_file

    state = load_file(f"{directory}/policy.safetensors")
    desc = json.load(open(f"{directory}/policy.json"))
    model = Mlp(desc["layer_widths"]).double()
    model.load_state_dict({k: v.double() for k, v in state.items() if k.startswith("layers.")})
    ref = json.load(open(f"{directory}/reference.json"))
    obs = torch.tensor(ref["observations"], dtype=torch.float64)
    z = (obs - state["input_normaliser.mean"]) / state["input_normaliser.std"]
    with torch.inference_mode():
        act = model(z) * state["target_normaliser.std"] + state["target_normaliser.mean"]
    err = (act - torch.tensor(ref["actions"], dtype=torch.float64)).abs().max().item()
    scale = act.abs().max().item()
    print(f"checkpoint {directory}: max |torch - gaitlab| = {err:.3e} (actions up to {scale:.2f})")
    if err > 1e-4 * max(scale, 1.0):
        raise SystemExit("mismatch")


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--check", metavar="DIR", help="verify a gaitlab checkpoint instead")
    args = parser.parse_args()
    if args.check:
        check(args.check)
    else:
        print(f"torch {torch.__version__}: MLP 48-256-256-256-12, batch 256, Adam lr 1e-3, L1, {ROWS} rows")
        for n in (1, 2):
            train_bench(n)
        infer_bench()
