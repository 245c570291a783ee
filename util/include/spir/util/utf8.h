#pragma once
// Text from elsewhere: is it well-formed UTF-8? Pure functions, thread-safe.

#include <istream>
#include <string_view>

namespace spir {

/// Well-formed UTF-8: shortest forms only, no surrogates, nothing past
/// U+10FFFF, no sequence cut short by the end. With `controls` false, also no
/// C0 or C1 control characters and no DEL (names and paths); with it true,
/// anything else goes (XML files, where TinyXML reads a cut-short sequence
/// past the end of its buffer).
bool isWellFormedUtf8(std::string_view text, bool controls);

/// Skips a UTF-8 byte-order mark (EF BB BF) at `in`'s read position, as an
/// editor on Windows puts first in a file; anything else is left unread.
/// Every reader of spir's text files calls it once, after opening.
void skipByteOrderMark(std::istream& in);

}  // namespace spir
