#!/usr/bin/env python3
"""The PyTorch reference of issue 10: the seed's network (6-128-128-64-3,
swish), inputs and outputs standardised on the training split, Adam with
one-cycle over 170 epochs, batch 450, no early stopping. Tracks the paths
with the network alone (closed loop, clamped to the limits) through the
Keras peer's own path and metric code (../shared/peers/keras/nik_keras.py),
so both Python references are judged the same way.

    python torch_reference.py --robot sim --data sim.parquet [--path circle ...] [--seed 0]

Prints one JSON object per path; training time in "train_seconds".
"""
import argparse, json, os, sys, time
import numpy as np, pandas as pd, torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "peers", "keras"))
import nik_keras as nk  # noqa: E402

a = argparse.ArgumentParser()
a.add_argument("--robot", required=True); a.add_argument("--data", required=True)
a.add_argument("--path", action="append"); a.add_argument("--seed", type=int, default=0)
a.add_argument("--epochs", type=int, default=170); a.add_argument("--threads", type=int, default=2)
a = a.parse_args()
torch.manual_seed(a.seed); torch.set_num_threads(a.threads)
df = pd.read_parquet(a.data)
X = df[["x", "y", "z", "q1_in", "q2_in", "q3_in"]].to_numpy(np.float32)
Y = df[["q1", "q2", "q3"]].to_numpy(np.float32)
perm = np.random.default_rng(a.seed).permutation(len(X)); n_val = len(X) // 10
tr, va = perm[n_val:], perm[:n_val]
xm, xs, ym, ys = X[tr].mean(0), X[tr].std(0), Y[tr].mean(0), Y[tr].std(0)
xt, yt = torch.tensor((X[tr] - xm) / xs), torch.tensor((Y[tr] - ym) / ys)
net = torch.nn.Sequential(torch.nn.Linear(6, 128), torch.nn.SiLU(), torch.nn.Linear(128, 128), torch.nn.SiLU(),
                          torch.nn.Linear(128, 64), torch.nn.SiLU(), torch.nn.Linear(64, 3))
opt = torch.optim.Adam(net.parameters(), lr=1e-3)
steps = (len(tr) + 449) // 450
sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=3e-3, epochs=a.epochs, steps_per_epoch=steps)
t0 = time.perf_counter()
for epoch in range(a.epochs):
    for b in torch.randperm(len(tr)).split(450):
        opt.zero_grad(); loss = torch.nn.functional.mse_loss(net(xt[b]), yt[b]); loss.backward()
        opt.step(); sched.step()
train_seconds = time.perf_counter() - t0
net.eval()
with torch.no_grad():
    val_mae = float(np.abs(net(torch.tensor((X[va] - xm) / xs)).numpy() * ys + ym - Y[va]).mean())
R = nk.ROBOTS[a.robot]
buf = np.empty((1, 6), np.float32)

def solver(p, q):
    buf[0, :3], buf[0, 3:] = p, q
    with torch.no_grad():
        return (net(torch.from_numpy((buf - xm) / xs)).numpy()[0] * ys + ym).astype(np.float64)

for name in a.path or list(nk.PATHS[a.robot]):
    P, _ = nk.make_path(a.robot, name)
    Q, _ = nk.track(R, P, solver)
    res = {"robot": a.robot, "path": os.path.basename(name), "seed": a.seed, "torch": torch.__version__,
           "epochs": a.epochs, "train_seconds": train_seconds, "val_mae_rad": val_mae}
    res.update(nk.metrics(R, P, Q))
    print(json.dumps(res), flush=True)
