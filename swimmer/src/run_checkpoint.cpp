// checkpoint.bin of `koi simulate`: magic, a JSON header (bookkeeping and the sizes that follow),
// the records and midlines as raw doubles, then the solver's own checkpoint bytes.
#include "run_checkpoint.hpp"

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include <nlohmann/json.hpp>
#include <openssl/evp.h>

#include "koi/formats.hpp"

namespace koi::swimmer::detail {
using json = nlohmann::json;

namespace {

constexpr char kMagic[8] = {'K', 'O', 'I', 'S', 'I', 'M', 'C', '2'};
// What checkpoint.bin began with before it held the whole run (the solver's file alone, with the
// bookkeeping in a checkpoint.json written after it).
constexpr char kSolverMagic[8] = {'K', 'O', 'I', 'C', 'K', 'P', 'T', '1'};
constexpr const char* kFormat = "koi.simulate-checkpoint/2";

static_assert(std::is_trivially_copyable_v<StepRecord> && sizeof(StepRecord) % sizeof(double) == 0,
              "records are stored as raw doubles");

void put_u64(std::string& out, std::uint64_t n) { out.append(reinterpret_cast<const char*>(&n), sizeof n); }
void put_raw(std::string& out, const void* p, size_t bytes) {
  if (bytes > 0) out.append(static_cast<const char*>(p), bytes);
}

struct Reader {
  const std::string& data;
  const std::string& path;
  size_t pos = 0;
  void take(void* p, size_t bytes) {
    if (bytes > data.size() - pos) throw std::runtime_error(path + ": checkpoint is truncated; use --restart");
    if (bytes > 0) std::memcpy(p, data.data() + pos, bytes);
    pos += bytes;
  }
  std::uint64_t u64() {
    std::uint64_t n;
    take(&n, sizeof n);
    return n;
  }
  // A count of items of `bytes` each, refused when the file cannot hold that many.
  size_t count(size_t bytes) {
    const std::uint64_t n = u64();
    if (bytes > 0 && n > (data.size() - pos) / bytes) throw std::runtime_error(path + ": checkpoint is truncated; use --restart");
    return static_cast<size_t>(n);
  }
};

}  // namespace

std::string sha256_hex(const std::string& text) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(text.data(), text.size(), md, &len, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed (OpenSSL)");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int k = 0; k < len; ++k) out += hex[md[k] >> 4], out += hex[md[k] & 15];
  return out;
}

void write_run_checkpoint(const std::string& path, const RunCheckpoint& c) {
  const json header = {{"format", kFormat},
                       {"fingerprint", c.fingerprint},
                       {"t_T", c.t_T},
                       {"next_snapshot", c.next_snapshot},
                       {"next_midline_T", c.next_midline_T},
                       {"next_checkpoint_T", c.next_checkpoint_T},
                       {"wall_s", c.wall_s},
                       {"record_bytes", sizeof(StepRecord)}};
  const std::string h = header.dump();
  std::string out(kMagic, sizeof kMagic);
  put_u64(out, h.size());
  out += h;
  put_u64(out, c.records.size());
  put_raw(out, c.records.data(), c.records.size() * sizeof(StepRecord));
  put_u64(out, c.midlines.size());
  for (const auto& m : c.midlines) {
    put_raw(out, &m.time_s, sizeof m.time_s);
    put_u64(out, m.points_m.size());
    for (const Vec2& p : m.points_m) put_raw(out, p.data(), 2 * sizeof(double));
  }
  put_u64(out, c.solver_state.size());
  out += c.solver_state;
  write_file_atomic(path, out);
}

RunCheckpoint read_run_checkpoint(const std::string& path, const std::string& expected_fingerprint) {
  const std::string data = read_file(path);
  if (data.size() >= sizeof kSolverMagic && std::memcmp(data.data(), kSolverMagic, sizeof kSolverMagic) == 0)
    throw std::runtime_error(path + ": a checkpoint written by an older koi simulate (it cannot be resumed "
                                    "digit for digit); use --restart or another -o");
  if (data.size() < sizeof kMagic || std::memcmp(data.data(), kMagic, sizeof kMagic) != 0)
    throw std::runtime_error(path + ": not a koi simulate checkpoint; use --restart or another -o");
  Reader r{data, path, sizeof kMagic};
  std::string h(r.count(1), '\0');
  r.take(h.data(), h.size());
  RunCheckpoint c;
  json header;
  try {
    header = json::parse(h);
    c.fingerprint = header.at("fingerprint").get<std::string>();
    c.t_T = header.at("t_T").get<double>();
    c.next_snapshot = header.at("next_snapshot").get<size_t>();
    c.next_midline_T = header.at("next_midline_T").get<double>();
    c.next_checkpoint_T = header.at("next_checkpoint_T").get<double>();
    c.wall_s = header.at("wall_s").get<double>();
    if (header.at("format").get<std::string>() != kFormat || header.at("record_bytes").get<size_t>() != sizeof(StepRecord))
      throw std::runtime_error("written by another version of koi simulate");
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": unreadable checkpoint header (" + e.what() + "); use --restart");
  }
  if (c.fingerprint != expected_fingerprint)
    throw std::runtime_error(path + ": a checkpoint of a different case or settings; use --restart or another -o");
  c.records.resize(r.count(sizeof(StepRecord)));
  r.take(c.records.data(), c.records.size() * sizeof(StepRecord));
  c.midlines.resize(r.count(sizeof(double)));
  for (auto& m : c.midlines) {
    r.take(&m.time_s, sizeof m.time_s);
    m.points_m.resize(r.count(2 * sizeof(double)));
    for (Vec2& p : m.points_m) r.take(p.data(), 2 * sizeof(double));
  }
  c.solver_state.resize(r.count(1));
  r.take(c.solver_state.data(), c.solver_state.size());
  return c;
}

}  // namespace koi::swimmer::detail
