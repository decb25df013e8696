// Run at configure time (DEM_MARCH=auto): exits with the highest x86-64 micro-architecture level
// (1-4) the build machine's processor runs.
int main() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("x86-64-v4")) return 4;
  if (__builtin_cpu_supports("x86-64-v3")) return 3;
  if (__builtin_cpu_supports("x86-64-v2")) return 2;
  return 1;
}
