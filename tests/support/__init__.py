"""What the tests share: fresh domains, requirements, network labs, rogue and TLS peers."""
