// Subnormal floats on the CPU. An x86 core takes a slow microcode path for every operation on a
// subnormal (|x| < 1.2e-38 in float32): training whose activations or gradients drift there
// slows down step by step. Measured on the demo (2 cores): seed 2 went from 0.9 to 2.8 s per
// step within three epochs while seeds 0 and 1 stayed at 0.5. Flushing them to zero (FTZ/DAZ,
// as torch.set_flush_denormal(True)) removes that path; values that small carry nothing a
// float32 model can use. On by default in every process that links dul, set before any thread
// starts so that every thread inherits it; DUL_FLUSH_DENORMALS=0 in the environment keeps them.
#pragma once

namespace dul {

// Whether this thread flushes subnormals to zero (the setting applied at start-up).
bool flushes_denormals();

}  // namespace dul
