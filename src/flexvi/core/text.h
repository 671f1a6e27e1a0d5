// Strict reading of numbers and quoting of user input in messages: the parsers of
// flexvi's input files share these so that every file refuses the same things
// ("1abc", NaN, 400-digit numbers) with the same kind of message.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace flexvi {

// The whole of `text` (surrounding blanks allowed) as a finite double; false for an
// empty field, trailing characters ("1abc"), NaN, inf, or a value that overflows.
bool ParseFiniteDouble(std::string_view text, double* value);
// The whole of `text` as a decimal integer in [min, max] (no sign unless min < 0).
bool ParseBoundedInt(std::string_view text, long min, long max, long* value);

// `text` for an error message: at most `max_chars` characters (longer input is cut with
// "..." and its length), bytes that are not printable UTF-8 shown as \xNN, in quotes.
std::string Quote(std::string_view text, size_t max_chars = 80);

// A file size for a message: "512 bytes", "3.5 MiB", "1.0 GiB".
std::string FormatBytes(uint64_t n);

// True when `text` is well-formed UTF-8 (what JSON output needs of file names).
bool IsValidUtf8(std::string_view text);

// A single-line reason from a library exception text: the "[json.exception.x.y] "
// prefix dropped, cut to `max_chars`, control characters removed.
std::string ShortReason(std::string_view what, size_t max_chars = 120);

}  // namespace flexvi
