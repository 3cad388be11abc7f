"""Command-line tools: ``blind-search-ik solve | demo | echo | load`` (:mod:`.cli`)."""
