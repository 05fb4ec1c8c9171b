# tests of clients
