// How the process treats freed memory. On the virtual machines dul runs on, the first touch of a
// fresh page is slow; glibc hands every freed block above its mmap threshold back to the kernel,
// so each forward pass faults its activations in again. Keeping freed memory in the heap for
// reuse removes those faults (what that gains: docs/performance.md); the price is that the
// resident size stays at its high-water mark. On by default in every process that links dul (tools, tests, benchmarks);
// DUL_KEEP_FREED_MEMORY=0 in the environment turns it off (the glibc defaults).
#pragma once

#include <string>

namespace dul {

// Whether this process keeps freed memory (the setting applied at start-up).
bool keeps_freed_memory();

// Applies the policy now (start-up does this once): true keeps freed memory in the heap
// (no mmap for large blocks, no trimming), false restores glibc's defaults.
void set_keep_freed_memory(bool on);

// Whether the heap is backed by transparent huge pages, for the start-up log: "on" when glibc
// was started with glibc.malloc.hugetlb (the `dul` router sets it for dul-torch, see
// apps/router_main.cc) and the kernel's THP mode allows it, else "off (why)".
std::string heap_huge_pages();

}  // namespace dul
