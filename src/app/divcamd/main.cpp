// divcamd: the camera daemon. Its pipeline is issue 8; until it lands this front end
// says so instead of pretending to run.
#include <iostream>

int main() {
  std::cerr << "divcamd: not built yet (the daemon is issue 8); use the `divcam` tool\n";
  return 2;
}
