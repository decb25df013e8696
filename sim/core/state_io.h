// Binary state for checkpoints: StateWriter appends values to a byte string, StateReader reads
// them back in the same order and refuses anything that does not fit (a truncated or foreign
// blob throws CheckpointError; it never reads past the end or allocates more than the blob holds).
// Values are written in the machine's byte order (checkpoints restart on the machine family that
// wrote them; the blob's header records the format, see core/simulation_state.cpp).
// Both classes are "visitors": a type lists its fields once in a visit_state(v, obj) function and
// the same list writes and reads it, so a field can never be saved but not restored.
#pragma once
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/vec.h"

namespace dem {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// FNV-1a, 64 bits: a checkpoint ends with the checksum of every byte before it. A change of
// any one byte always changes it (each step of the hash is a bijection of its state), so a
// flipped byte is refused instead of restored into a different run.
inline std::uint64_t state_checksum(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : bytes) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
  return h;
}

template <class T>
inline constexpr bool kRawState = std::is_trivially_copyable_v<T> || std::is_same_v<T, Vec3>;

class StateWriter {
 public:
  template <class T>
    requires kRawState<T>
  void operator()(const T& v) { put(&v, sizeof v); }
  template <class T>
  void operator()(const std::vector<T>& v) {
    const std::uint64_t n = v.size();
    put(&n, sizeof n);
    if constexpr (kRawState<T>) put(v.data(), n * sizeof(T));
    else for (const T& e : v) visit_state(*this, e);
  }
  void operator()(const std::string& s) {
    const std::uint64_t n = s.size();
    put(&n, sizeof n);
    put(s.data(), n);
  }
  template <class T>
  void operator()(const std::optional<T>& o) {
    const std::uint8_t has = o.has_value();
    (*this)(has);
    if (has) (*this)(*o);
  }
  // A nested block with its length in front, so a reader can check it used exactly that much.
  void block(const std::string& bytes) { (*this)(bytes); }

  const std::string& bytes() const { return out_; }
  std::string take() { return std::move(out_); }

 private:
  // An empty vector's data() may be null, which memcpy and append must not see (found by fuzzing).
  void put(const void* p, std::size_t n) {
    if (n) out_.append(static_cast<const char*>(p), n);
  }
  std::string out_;
};

class StateReader {
 public:
  explicit StateReader(std::string_view in, std::string what = "checkpoint")
      : in_(in), what_(std::move(what)) {}

  template <class T>
    requires kRawState<T>
  void operator()(T& v) { get(&v, sizeof v); }
  template <class T>
  void operator()(std::vector<T>& v) {
    std::uint64_t n;
    get(&n, sizeof n);
    // Every element takes at least one byte: a length beyond the rest is corrupt, not a request
    // for a huge allocation.
    if (n > remaining() / (kRawState<T> ? sizeof(T) : 1)) fail("an array longer than the data");
    v.resize(static_cast<std::size_t>(n));
    if constexpr (kRawState<T>) get(v.data(), n * sizeof(T));
    else for (T& e : v) visit_state(*this, e);
  }
  void operator()(std::string& s) {
    std::uint64_t n;
    get(&n, sizeof n);
    if (n > remaining()) fail("a string longer than the data");
    s.assign(in_.data() + pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
  }
  template <class T>
  void operator()(std::optional<T>& o) {
    std::uint8_t has;
    (*this)(has);
    if (has > 1) fail("a bad optional flag");
    if (has) {
      T v{};
      (*this)(v);
      o = v;
    } else {
      o.reset();
    }
  }
  std::string block() {
    std::string b;
    (*this)(b);
    return b;
  }

  std::size_t remaining() const { return in_.size() - pos_; }
  void expect_end() const {
    if (remaining() != 0) fail(std::to_string(remaining()) + " unread bytes at the end");
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw CheckpointError(what_ + " is corrupt or from another build: " + why);
  }
  // Checks an invariant of the data read (indices in range, matching sizes).
  void require(bool ok, const char* why) const {
    if (!ok) fail(why);
  }

 private:
  void get(void* p, std::size_t n) {
    if (n > remaining()) fail("it ends early");
    if (n == 0) return;  // p may be an empty vector's null data() (found by fuzzing)
    std::memcpy(p, in_.data() + pos_, n);
    pos_ += n;
  }
  std::string_view in_;
  std::size_t pos_ = 0;
  std::string what_;
};

}  // namespace dem
