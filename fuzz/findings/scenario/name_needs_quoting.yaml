name: 'box #2'
