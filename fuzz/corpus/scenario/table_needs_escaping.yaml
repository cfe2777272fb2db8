tables: ["5.1\"x"]
