// Subnormal floats on the CPU. An x86 core takes a slow microcode path for every operation on a
// subnormal (|x| < 1.2e-38 in float32): training whose activations or gradients drift there
// slows down step by step (one demo seed did, threefold: docs/demo-findings.md, "Speed:
// subnormal floats"). Flushing them to zero (FTZ/DAZ,
// as torch.set_flush_denormal(True)) removes that path; values that small carry nothing a
// float32 model can use. On by default in every process that links dul, set before any thread
// starts so that every thread inherits it; DUL_FLUSH_DENORMALS=0 in the environment keeps them.
#pragma once

namespace dul {

// Whether this thread flushes subnormals to zero (the setting applied at start-up).
bool flushes_denormals();

}  // namespace dul
