# The device daemon (ftd-puppet) is built here; it links ftd_drivers and ftd_core.
