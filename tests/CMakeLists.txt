# Integration tests (they cross layers or start processes).
