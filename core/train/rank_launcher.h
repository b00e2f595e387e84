// `dul train --nproc N`: N local ranks of this same command, with the environment torchrun
// sets (RANK, LOCAL_RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT) and the cores shared out.
#pragma once

#include <string>
#include <vector>

namespace dul {

// A free TCP port on loopback (the kernel's choice for port 0), 29500 if none can be had.
int free_tcp_port();

// Runs /proc/self/exe with `argv_without_nproc` N times; returns the worst exit status.
int spawn_local_ranks(int nproc, const std::vector<std::string>& argv_without_nproc);

}  // namespace dul
