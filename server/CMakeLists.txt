# magcal-server: config, wiring of concrete storage to the HTTP layer.
