#include "actiond/service/token_file.hpp"

#include "actiond/core/error.hpp"

#include <fmt/format.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace actiond::service {

std::string read_token_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError("service.token_file '" + path + "': cannot read it: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw InputError("service.token_file '" + path + "': not a regular file");
  if (st.st_mode & (S_IROTH | S_IWOTH))
    throw InputError("service.token_file '" + path +
                     "': refusing a token file that every user may read or write "
                     "(mode " +
                     fmt::format("{:04o}", st.st_mode & 07777) + "); run: chmod o-rw '" + path + "'");
  std::ifstream f(path);
  if (!f) throw InputError("service.token_file '" + path + "': cannot read it");
  std::stringstream s;
  s << f.rdbuf();
  std::string t = s.str();
  const char* ws = " \t\r\n";
  t.erase(0, t.find_first_not_of(ws));
  t.erase(t.find_last_not_of(ws) + 1);
  if (t.empty())
    throw InputError("service.token_file '" + path + "': the file is empty (expected the token)");
  if (t.find_first_of(ws) != std::string::npos)
    throw InputError("service.token_file '" + path + "': the token must be one word without spaces");
  return t;
}

}  // namespace actiond::service
