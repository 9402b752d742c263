; OGAMUS "open_close" domain: find an object, go close, look at it, inspect, open or close it.
;
; Same vocabulary and conventions as on.pddl (read its header): fluents close_to, viewing, open,
; holding, hand_free are perceived; discovered is derived for every object in the problem;
; inspected and manipulated are derived by the belief (see on.pddl); openable etc. are static.
; Reference goals: (exists (?o1 - drawer) (and (inspected ?o1) (open ?o1) (manipulated ?o1)))
; and the same with (not (open ?o1)); manipulated makes the agent act even when the state holds.
;
; get_close_and_look_at ?o makes viewing false for every other object (see on.pddl).

(define (domain open_close)
  (:requirements :strips :typing :negative-preconditions :existential-preconditions
                 :disjunctive-preconditions :conditional-effects)

  (:predicates
    (discovered ?o - object)
    (inspected ?o - object)
    (manipulated ?o - object)
    (close_to ?o - object)
    (viewing ?o - object)
    (hand_free)
    (holding ?o - object)
    (on ?o ?r - object)
    (inside ?o ?c - object)
    (open ?o - object)
    (openable ?o - object)
    (pickupable ?o - object)
    (receptacle ?o - object)
    (container ?o - object))

  (:action get_close_and_look_at
    :parameters (?o - object)
    :precondition (discovered ?o)
    :effect (and (forall (?x - object) (not (viewing ?x))) (close_to ?o) (viewing ?o)))

  (:action inspect
    :parameters (?o - object)
    :precondition (and (discovered ?o) (close_to ?o) (viewing ?o))
    :effect (inspected ?o))

  (:action open
    :parameters (?o - object)
    :precondition (and (discovered ?o) (close_to ?o) (viewing ?o) (hand_free) (openable ?o) (not (open ?o)))
    :effect (and (open ?o) (manipulated ?o)))

  (:action close
    :parameters (?o - object)
    :precondition (and (discovered ?o) (close_to ?o) (viewing ?o) (hand_free) (openable ?o) (open ?o))
    :effect (and (not (open ?o)) (manipulated ?o))))
