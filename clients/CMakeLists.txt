# magcal_clients and the magcal command-line tool.
