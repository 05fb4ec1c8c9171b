add_subdirectory(wire)
# magcal_wire: the JSON wire schema shared with clients.
# magcal_api: HTTP handlers over the core (no concrete storage here).
