#include "core/train/loop_options.h"

namespace dul {

const EnumTable<Precision>& enum_table(Precision) {
  static const EnumTable<Precision> t = {{"fp32", Precision::Fp32}, {"fp16", Precision::Fp16}, {"bf16", Precision::Bf16}};
  return t;
}

const EnumTable<NanPolicy>& enum_table(NanPolicy) {
  static const EnumTable<NanPolicy> t = {{"stop", NanPolicy::Stop}, {"skip", NanPolicy::Skip}};
  return t;
}

}  // namespace dul
