; a domain will go here
