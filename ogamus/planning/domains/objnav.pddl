; OGAMUS "objnav" domain (object goal navigation): find an object, go close to it and look at it.
; Reference goal: (exists (?o1 - alarmclock) (and (viewing ?o1) (close_to ?o1))).
;
; Same vocabulary as on.pddl (read its header). Only get_close_and_look_at changes the state; the other
; predicates are declared so that goals may also constrain perceived relations, e.g.
; (exists (?a - apple ?t - diningtable) (and (on ?a ?t) (close_to ?a) (viewing ?a))).

(define (domain objnav)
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
    :effect (and (forall (?x - object) (not (viewing ?x))) (close_to ?o) (viewing ?o))))
