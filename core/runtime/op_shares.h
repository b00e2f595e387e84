// Where a pass's time goes, per LibTorch operator: self time (an op's time minus the ops it
// called), summed per op name over every thread, through LibTorch's RecordFunction callbacks.
// Used by bench/model_bench and by `DUL_OP_SHARES=1 dul <command>`, which prints the table when
// the command ends. The callbacks cost a few microseconds per op, so totals run a little long.
// By::Shape keys each op by its name and its tensor inputs' shapes as well
// (`DUL_OP_SHARES=shapes`), which tells which call of a common op (a convolution, mm) is slow.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dul {

class OpShares {
 public:
  enum class By { Name, Shape };
  explicit OpShares(By by = By::Name);  // starts recording
  ~OpShares();                          // stops
  OpShares(const OpShares&) = delete;
  OpShares& operator=(const OpShares&) = delete;

  // (op name, self seconds), largest first.
  std::vector<std::pair<std::string, double>> self_seconds() const;
  // "  aten::mkldnn_convolution   61.2%  ..." for the `top` largest, the rest summed.
  std::string table(int top = 10) const;

 private:
  uint64_t handle_ = 0;
};

}  // namespace dul
