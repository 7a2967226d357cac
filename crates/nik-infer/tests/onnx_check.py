#!/usr/bin/env python3
"""Runs nik's exported ONNX files through onnxruntime and compares them with
the outputs nik wrote (its engine and its f64 reference): max |diff| <= 1e-5.

    NIK_ONNX_CHECK_DIR=/tmp/nik-onnx cargo test --release -p nik-infer --test onnx
    python3 crates/nik-infer/tests/onnx_check.py /tmp/nik-onnx

Needs `pip install onnxruntime numpy`. Exits non-zero on any failure or when
the directory holds no check files.
"""

import json
import pathlib
import sys

import numpy as np
import onnxruntime as ort

TOL = 1e-5


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    root = pathlib.Path(sys.argv[1])
    cases = sorted(root.glob("*.onnx"))
    if not cases:
        print(f"no .onnx files in {root}")
        return 1
    passed = failed = 0
    for onnx_path in cases:
        doc = json.loads(onnx_path.with_suffix(".json").read_text())
        sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
        (inp,) = sess.get_inputs()
        (out,) = sess.get_outputs()
        assert inp.name == "input" and out.name == "joints", (inp.name, out.name)
        x = np.asarray(doc["inputs"], dtype=np.float32)
        (y,) = sess.run(["joints"], {"input": x})
        worst = 0.0
        for key in ("engine_outputs", "reference_outputs"):
            want = np.asarray(doc[key], dtype=np.float64)
            assert y.shape == want.shape, (onnx_path.name, key, y.shape, want.shape)
            worst = max(worst, float(np.max(np.abs(y.astype(np.float64) - want))))
        ok = worst <= TOL
        print(f"{'ok  ' if ok else 'FAIL'} {doc['model']}: max |onnxruntime - nik| = {worst:.2e}")
        passed += ok
        failed += not ok
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
