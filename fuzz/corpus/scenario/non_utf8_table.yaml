tables: ["ÿ"]
