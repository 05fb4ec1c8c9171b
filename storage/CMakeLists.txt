# magcal_storage: the SQLite implementation of core's store interface.
