// What a plugin factory receives besides its own options: the device, and what other
// components and the host (the trainer, the priors run) provide, each by its type. A
// provision is a struct that names itself for messages:
//
//   struct ControlNetShape { static constexpr const char* what = "the ControlNet's dimensions"; ... };
//   ctx.provide(ControlNetShape{...});                 // in the ControlNet's factory
//   const auto& cn = ctx.need<ControlNetShape>();       // in the projector's
//
// A factory declares what it needs and provides beside its registration (Wiring, in
// core/registry/registry.h). Building through the registry holds it to that declaration: need() or
// provide() of an undeclared provision is an error naming both, so the declarations stay true
// and `dul weights keys` builds a component's providers first from them alone. A provision
// with `static constexpr bool from_host = true` is what a family's host gives every member
// (the trainer's parameter groups to an optimizer, the prior kind to a prior source): its
// members need no declaration for it. Torch-free, so that dul-lite builds datasets.
#pragma once

#include <algorithm>
#include <any>
#include <map>
#include <string>
#include <type_traits>
#include <typeindex>
#include <typeinfo>
#include <vector>

#include "core/error.h"

namespace dul {

template <class T, class = void>
struct is_host_provision : std::false_type {};
template <class T>
struct is_host_provision<T, std::void_t<decltype(T::from_host)>> : std::bool_constant<T::from_host> {};

// A provision's type and its name for messages.
struct ProvisionId {
  std::type_index type;
  const char* what;
};
template <class T>
ProvisionId provision_id() {
  return {std::type_index(typeid(T)), T::what};
}

// What one factory needs from the components built before it, and what it provides to those
// after it.
struct Wiring {
  std::vector<ProvisionId> needs, provides;

  template <class... T>
  static Wiring needing() {
    Wiring w;
    (w.needs.push_back(provision_id<T>()), ...);
    return w;
  }
  template <class... T>
  Wiring providing() && {
    (provides.push_back(provision_id<T>()), ...);
    return std::move(*this);
  }
  template <class... T>
  static Wiring providing_only() {
    return Wiring{}.providing<T...>();
  }
};

class BuildContext {
 public:
  // Torch-free: factories read it as torch::Device(ctx.device).
  std::string device = "cpu";  // cpu, cuda or cuda:N

  template <class T>
  void provide(T value) {
    const ProvisionId id = provision_id<T>();
    if (building_ && !declares(building_wiring_->provides, id))
      throw RegistryError(building_name_ + " provides " + id.what + " without declaring it (its Wiring)");
    provided_[id.type] = std::move(value);
    by_[id.type] = building_ ? building_name_ : "the host";
  }

  // The provision, or an error naming it and what needs it.
  template <class T>
  const T& need() const {
    const ProvisionId id = provision_id<T>();
    if (!is_host_provision<T>::value && building_ && !declares(building_wiring_->needs, id))
      throw RegistryError(building_name_ + " needs " + id.what + " without declaring it (its Wiring)");
    const T* v = find<T>();
    if (!v)
      throw ConfigError((building_ ? building_name_ : std::string("this build")) + " needs " + id.what +
                        ", which nothing built before it provides");
    return *v;
  }
  template <class T>
  const T* find() const {
    auto it = provided_.find(std::type_index(typeid(T)));
    return it == provided_.end() ? nullptr : std::any_cast<T>(&it->second);
  }
  // Who provided it ("the host" outside any build), for messages; "" when nothing did.
  template <class T>
  std::string provider() const {
    auto it = by_.find(std::type_index(typeid(T)));
    return it == by_.end() ? "" : it->second;
  }

  // Set by the registry around one factory call (core/registry/registry.h).
  class Building {
   public:
    Building(BuildContext& ctx, std::string name, const Wiring& wiring)
        : ctx_(ctx), name_(ctx.building_name_), wiring_(ctx.building_wiring_), was_(ctx.building_) {
      ctx.building_ = true;
      ctx.building_name_ = std::move(name);
      ctx.building_wiring_ = &wiring;
    }
    ~Building() {
      ctx_.building_ = was_;
      ctx_.building_name_ = name_;
      ctx_.building_wiring_ = wiring_;
    }
    Building(const Building&) = delete;
    Building& operator=(const Building&) = delete;

   private:
    BuildContext& ctx_;
    std::string name_;
    const Wiring* wiring_;
    bool was_;
  };

 private:
  static bool declares(const std::vector<ProvisionId>& list, const ProvisionId& id) {
    return std::any_of(list.begin(), list.end(), [&](const ProvisionId& p) { return p.type == id.type; });
  }
  std::map<std::type_index, std::any> provided_;
  std::map<std::type_index, std::string> by_;
  bool building_ = false;
  std::string building_name_;
  const Wiring* building_wiring_ = nullptr;
};

}  // namespace dul
