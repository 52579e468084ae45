// A reader for the small Python pickles (protocol 0, the text protocol) that PyTables writes
// into HDF5 attributes: pandas keeps a table's column MultiIndex there (DeepLabCut's
// (scorer, [individual,] bodypart, coord) tuples in `values_block_0_kind`). Only the opcodes
// those attributes use are understood; anything else is an error naming the opcode, never a
// guess.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace koi::fit::detail {

struct PickleValue;
using PickleList = std::vector<PickleValue>;

struct PickleValue {
  // none, integer, real, text, list or tuple (both held as a list), dict (as key/value pairs).
  enum class Kind { none, integer, real, text, list, dict } kind = Kind::none;
  long long integer = 0;
  double real = 0.0;
  std::string text;
  std::shared_ptr<PickleList> items;  // list/tuple elements, or dict keys and values alternating
  const PickleList& list() const {
    static const PickleList empty;
    return items ? *items : empty;
  }
};

struct PickleError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws PickleError on an unknown opcode, a protocol-2+ pickle or a malformed stream.
PickleValue unpickle_protocol0(const std::string& bytes);

}  // namespace koi::fit::detail
