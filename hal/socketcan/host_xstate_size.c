/* Prints the size in bytes of the host CPU's XSAVE area for the features the kernel enabled
 * (CPUID leaf 0xD, sub-leaf 0, EBX). ptrace(PTRACE_SETREGSET, NT_X86_XSTATE) on this host needs
 * a buffer of at least this size; uml_kernel.sh builds User-Mode Linux with it. */
#include <cpuid.h>
#include <stdio.h>

int main(void) {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid_count(0xD, 0, &eax, &ebx, &ecx, &edx) || ebx == 0) {
    fprintf(stderr, "host_xstate_size: CPUID leaf 0xD not available\n");
    return 1;
  }
  printf("%u\n", ebx);
  return 0;
}
