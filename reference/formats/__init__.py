"""The file formats other tools read and write: ITF traces (:mod:`.itf`), event logs
(:mod:`.event_log`), and the strict JSON both are parsed with (:mod:`.strict_json`)."""
