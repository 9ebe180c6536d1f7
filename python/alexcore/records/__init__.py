"""Records: flights as data (docs/records.md). record (the Record: channels and JSON metadata, its
files, mapped CSV import), cards (maneuver cards, docs/cards.md), sensors (the sensor model: noise-free
outputs, then noise, rates and dropouts, docs/sensors.md), synthetic (a card flown and measured:
``alexcore simulate``)."""
