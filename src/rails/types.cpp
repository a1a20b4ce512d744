#include "divcam/rails/types.hpp"

#include <cstddef>

namespace divcam::rails {
namespace {

// The enumerator whose name (in the enum's order in `names`) is `text`.
template <typename Enum, std::size_t N>
std::optional<Enum> parse(std::string_view text, const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i)
    if (text == names[i]) return static_cast<Enum>(i);
  return std::nullopt;
}

}  // namespace

std::string_view name(Polarity polarity) { return kPolarityNames[static_cast<std::size_t>(polarity)]; }
std::optional<Polarity> parse_polarity(std::string_view text) { return parse<Polarity>(text, kPolarityNames); }

std::string_view name(PairChoice choice) { return kPairChoiceNames[static_cast<std::size_t>(choice)]; }
std::optional<PairChoice> parse_pair_choice(std::string_view text) { return parse<PairChoice>(text, kPairChoiceNames); }

}  // namespace divcam::rails
