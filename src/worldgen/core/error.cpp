#include <worldgen/core/error.h>

namespace wg {

void check_failed(const char* expr, const char* file, int line, const std::string& msg) {
  throw InternalError(fmt::format("check failed: {} at {}:{}{}{}", expr, file, line,
                                  msg.empty() ? "" : ": ", msg));
}

}  // namespace wg
